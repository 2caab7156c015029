// Parses a BVH file with three.js's BVHLoader and prints its bone and frame counts (its
// bones include one per End Site).
// Run from a folder where `npm install three` was done:
//   node /path/to/threejs_import_check.mjs FILE.bvh
import { readFileSync } from "node:fs";
import { BVHLoader } from "three/examples/jsm/loaders/BVHLoader.js";

const text = readFileSync(process.argv[2], "utf8");
const result = new BVHLoader().parse(text);
const track = result.clip.tracks[0];
console.log(`bones=${result.skeleton.bones.length} frames=${track.times.length}`);
