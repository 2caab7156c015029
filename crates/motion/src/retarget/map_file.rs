//! A user's own rig map: a small TOML file of `role = "joint name"` lines, for rigs whose names
//! the guess gets wrong. Roles the file leaves out are guessed.
//!
//! ```toml
//! # my_rig.toml
//! hips = "pelvis_jnt"
//! left_upper_leg = "thigh_L_jnt"
//! left_forearm = "elbow_L_jnt"
//! ```

use std::path::Path;

use super::maps::{guess, MapSource, RigMap};
use super::roles::{Role, RoleMap};
use crate::error::MapFileError;
use crate::skeleton::Skeleton;

/// The role names a map file may use, for error messages.
fn role_names() -> String {
    Role::ALL.iter().map(|r| r.name()).collect::<Vec<_>>().join(", ")
}

/// Reads the map file at `path` for `skeleton`.
pub fn read_map_file(path: &Path, skeleton: &Skeleton) -> Result<RigMap, MapFileError> {
    let in_file = |mut e: MapFileError| {
        e.path = Some(path.to_path_buf());
        e
    };
    let text = std::fs::read_to_string(path).map_err(|e| in_file(MapFileError::new(None, e.to_string())))?;
    parse_map(&text, skeleton).map_err(in_file).map(|mut m| {
        m.source = MapSource::File(path.display().to_string());
        m
    })
}

/// Parses a map file's text; errors name the line.
pub fn parse_map(text: &str, skeleton: &Skeleton) -> Result<RigMap, MapFileError> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| MapFileError::new(e.span().map(|span| line_of(text, span.start)), e.message()))?;
    // Roles the file does not name are guessed, when the guess works; the file may be all there is.
    let mut map = guess(skeleton).unwrap_or_default();
    let mut named = Vec::new();
    for (key, value) in &table {
        let line = key_line(text, key);
        let at = |message: String| MapFileError::new(Some(line), message);
        let role = Role::parse(key).ok_or_else(|| at(format!("`{key}` is not a role (roles: {})", role_names())))?;
        let name = value.as_str().ok_or_else(|| at(format!("`{key}` must name a joint in quotes")))?;
        let joint = skeleton.find(name).ok_or_else(|| {
            at(format!("the rig has no joint `{name}` (it has {})", skeleton.joint_names().join(", ")))
        })?;
        // A joint plays one role: the file's choice replaces a guessed one.
        if let Some(other) = map.role_of(joint).filter(|r| *r != role) {
            if named.contains(&other) {
                return Err(at(format!("`{name}` already plays {}", other.name())));
            }
            map.set(other, None);
        }
        map.set(role, Some(joint));
        named.push(role);
    }
    named.sort_by_key(|r| r.index());
    check_complete(&map)?;
    Ok(RigMap { map, source: MapSource::File(String::new()), from_file: named })
}

fn check_complete(map: &RoleMap) -> Result<(), MapFileError> {
    let missing: Vec<String> = map.missing_required().iter().map(|r| r.name()).collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(MapFileError::new(None, format!("no joint plays {} (name them in the map file)", missing.join(", "))))
    }
}

/// The 1-based line of byte offset `at`.
fn line_of(text: &str, at: usize) -> usize {
    text[..at.min(text.len())].matches('\n').count() + 1
}

/// The line on which `key` is set (bare or quoted), for messages about its value.
fn key_line(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| {
            let l = l.trim_start();
            let rest = l.strip_prefix(key).or_else(|| l.strip_prefix(&format!("\"{key}\"")));
            rest.is_some_and(|r| r.trim_start().starts_with('='))
        })
        .map_or(1, |i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::retarget::fixtures::cmu_like;
    use crate::skeleton::Side::Left;

    #[test]
    fn a_map_file_overrides_the_guess_and_says_what_it_named() {
        let sk = cmu_like();
        let m = parse_map("# the upper neck\nneck = \"Neck\"\nleft_toe = \"LeftToeBase\"\n", &sk).unwrap();
        assert_eq!(m.map.get(Role::Neck), sk.find("Neck"));
        assert_eq!(m.from_file, vec![Role::Neck, Role::Toe(Left)]);
        assert_eq!(m.map.get(Role::Hips), sk.find("Hips"), "the rest is guessed");
    }

    #[test]
    fn bad_map_files_name_the_line() {
        let sk = cmu_like();
        let cases = [
            ("hips = \"Hips\"\nleft_elbow = \"LeftForeArm\"\n", "line 2: `left_elbow` is not a role"),
            ("\n\nhead = \"Skull\"\n", "line 3: the rig has no joint `Skull`"),
            ("hips = 3\n", "line 1: `hips` must name a joint in quotes"),
            ("hips = \"Hips\"\nhead = \n", "line 2"),
            ("head = \"Hips\"\nhips = \"Hips\"\n", "line 2: `Hips` already plays head"),
        ];
        for (text, expected) in cases {
            let e = parse_map(text, &sk).unwrap_err();
            assert!(e.to_string().starts_with(expected), "{text:?}: {e}");
            assert_eq!(e.line, expected[5..6].parse().ok(), "{text:?}: {e:?}");
        }
    }

    #[test]
    fn a_file_read_from_disk_names_its_path() {
        let dir = std::env::temp_dir().join(format!("stylemotion-map-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("rig.toml");
        std::fs::write(&path, "hips = \"Pelvis\"\n").unwrap();
        let e = read_map_file(&path, &cmu_like()).unwrap_err();
        assert!(e.to_string().contains("rig.toml: line 1"), "{e}");
        assert_eq!((e.path.as_deref(), e.line), (Some(path.as_path()), Some(1)));
        std::fs::write(&path, "hips = \"Hips\"\n").unwrap();
        let m = read_map_file(&path, &cmu_like()).unwrap();
        assert!(m.report(&cmu_like()).contains("rig.toml (1 roles named, 20 guessed)"), "{}", m.report(&cmu_like()));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
