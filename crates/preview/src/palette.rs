//! One fixed palette for every frame of a GIF, so that colours do not flicker from frame to frame:
//! the colours the renderer draws plus the blends its smoothed edges fall between; any other
//! colour maps to the entry nearest its cell on a 6-bit-per-channel grid.

use std::collections::HashMap;

use crate::look::{self, Rgb};

const BITS: u32 = 6;
const UNSET: u8 = u8::MAX;

#[derive(Clone)]
pub struct Palette {
    colours: Vec<Rgb>,
    exact: HashMap<Rgb, u8>,
    cells: Vec<u8>,
}

impl Palette {
    /// The preview palette ([`look::colours`] and [`look::edge_blends`], duplicates dropped).
    pub fn preview() -> Palette {
        let mut colours: Vec<Rgb> = Vec::new();
        for c in look::colours().into_iter().chain(look::edge_blends()) {
            if !colours.contains(&c) && colours.len() < UNSET as usize {
                colours.push(c);
            }
        }
        let exact = colours.iter().enumerate().map(|(i, &c)| (c, i as u8)).collect();
        Palette { colours, exact, cells: vec![UNSET; 1 << (3 * BITS)] }
    }

    /// The palette as the GIF's global colour table (`r g b` per entry).
    pub fn table(&self) -> Vec<u8> {
        self.colours.iter().flatten().copied().collect()
    }

    /// The entry for `c`: exact when `c` is a palette colour, else the one nearest the centre of
    /// `c`'s cell (off by at most 2 per channel from the nearest to `c` itself).
    pub fn index(&mut self, c: Rgb) -> u8 {
        if let Some(&i) = self.exact.get(&c) {
            return i;
        }
        let key = c.iter().fold(0usize, |k, &v| (k << BITS) | (v >> (8 - BITS)) as usize);
        if self.cells[key] == UNSET {
            let half = 1u8 << (7 - BITS);
            self.cells[key] = self.nearest(c.map(|v| (v & !((1u8 << (8 - BITS)) - 1)) | half));
        }
        self.cells[key]
    }

    fn nearest(&self, c: Rgb) -> u8 {
        let dist = |p: &Rgb| -> i32 { (0..3).map(|i| (p[i] as i32 - c[i] as i32).pow(2)).sum() };
        self.colours.iter().enumerate().min_by_key(|(_, p)| dist(p)).map(|(i, _)| i as u8).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_colours_map_to_themselves_and_others_to_the_nearest() {
        let mut p = Palette::preview();
        assert!(p.table().len() <= 256 * 3);
        for c in look::colours() {
            let i = p.index(c);
            assert_eq!(p.colours[i as usize], c);
        }
        let near_red = p.index([220, 25, 28]);
        assert_eq!(p.colours[near_red as usize], look::CONTACT);
    }
}
