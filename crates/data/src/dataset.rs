//! A prepared dataset: every clip encoded at 30 fps, its split, the training windows and the
//! normalisation statistics, ready for training in seconds.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::error::DataError;
use crate::representation::{EncodeSettings, FrameLayout, Start, CONTACT_CHANNELS, ROOT_CHANNELS};
use crate::rig::Rig;
use crate::sources::Layout;
use crate::split::Split;
use crate::stats::NormStats;

/// Everything that changes a prepared dataset besides its source files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PrepareSettings {
    pub fps: f64,
    pub window: usize,
    pub stride: usize,
    pub test_fraction: f64,
    /// Add a left/right-mirrored copy of every training clip.
    pub mirror: bool,
    /// Skeleton units per metre; `None` uses the layout's known scale or estimates it from the legs.
    pub units_per_metre: Option<f64>,
    pub encode: EncodeSettings,
}

impl Default for PrepareSettings {
    fn default() -> Self {
        PrepareSettings {
            fps: 30.0,
            window: 32,
            stride: 8,
            test_fraction: 0.1,
            mirror: false,
            units_per_metre: None,
            encode: EncodeSettings::default(),
        }
    }
}

/// One encoded clip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PreparedClip {
    pub name: String,
    pub path: PathBuf,
    pub content: usize,
    pub style: usize,
    pub split: Split,
    /// True for the mirrored copy of a training clip.
    pub mirrored: bool,
    pub source_fps: f64,
    pub frames: usize,
    /// `frames × layout.width()` raw (unnormalised) values.
    pub features: Vec<f32>,
    pub start: Start,
}

/// A training window: `window` frames of a clip from `start`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Window {
    pub clip: u32,
    pub start: u32,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PreparedDataset {
    pub source: PathBuf,
    pub layout: Layout,
    pub settings: PrepareSettings,
    /// The reference skeleton (the first clip's) as BVH text; decode with [`PreparedDataset::rig`].
    pub rig_bvh: String,
    pub units_per_metre: f64,
    pub frame_layout: FrameLayout,
    pub contents: Vec<String>,
    pub styles: Vec<String>,
    pub clips: Vec<PreparedClip>,
    pub windows: Vec<Window>,
    /// Statistics of the training windows' frames (contacts left raw).
    pub stats: NormStats,
    /// Clips that could not be used, and why.
    pub problems: Vec<String>,
}

/// A batch in the network's layout: channels first, `[batch, channels, frames]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WindowBatch {
    pub batch: usize,
    pub frames: usize,
    /// Normalised rotation channels, `[batch, rotations, frames]`.
    pub rotations: Vec<f32>,
    /// Normalised root channels, `[batch, 4, frames]`.
    pub root: Vec<f32>,
    /// Foot contacts in {0, 1}, `[batch, 4, frames]`.
    pub contacts: Vec<f32>,
    pub content: Vec<usize>,
    pub style: Vec<usize>,
}

impl PreparedDataset {
    pub fn rig(&self) -> Result<Rig, DataError> {
        Rig::from_bvh_text(&self.rig_bvh, self.units_per_metre)
    }

    pub fn windows_of(&self, split: Split) -> Vec<Window> {
        self.windows.iter().copied().filter(|w| self.clips[w.clip as usize].split == split).collect()
    }

    pub fn train_windows(&self) -> Vec<Window> {
        self.windows_of(Split::Train)
    }

    pub fn test_windows(&self) -> Vec<Window> {
        self.windows_of(Split::Test)
    }

    /// The raw frames of a window, `window × width`.
    pub fn window_frames(&self, w: Window) -> &[f32] {
        let width = self.frame_layout.width();
        let clip = &self.clips[w.clip as usize];
        let start = w.start as usize * width;
        &clip.features[start..start + self.settings.window * width]
    }

    /// Normalised windows, transposed to channels-first, with their labels.
    pub fn batch(&self, windows: &[Window]) -> WindowBatch {
        let t = self.settings.window;
        let layout = self.frame_layout;
        let (r, width) = (layout.rotations, layout.width());
        let mut b = WindowBatch {
            batch: windows.len(),
            frames: t,
            rotations: vec![0.0; windows.len() * r * t],
            root: vec![0.0; windows.len() * ROOT_CHANNELS * t],
            contacts: vec![0.0; windows.len() * CONTACT_CHANNELS * t],
            ..WindowBatch::default()
        };
        let mut row = vec![0.0f32; width];
        for (i, w) in windows.iter().enumerate() {
            let clip = &self.clips[w.clip as usize];
            b.content.push(clip.content);
            b.style.push(clip.style);
            for (f, raw) in self.window_frames(*w).chunks_exact(width).enumerate() {
                row.copy_from_slice(raw);
                self.stats.normalise(&mut row);
                for (c, v) in row[..r].iter().enumerate() {
                    b.rotations[(i * r + c) * t + f] = *v;
                }
                for c in 0..ROOT_CHANNELS {
                    b.root[(i * ROOT_CHANNELS + c) * t + f] = row[layout.root_start() + c];
                }
                for c in 0..CONTACT_CHANNELS {
                    b.contacts[(i * CONTACT_CHANNELS + c) * t + f] = raw[layout.contact_start() + c];
                }
            }
        }
        b
    }

    /// Total frames and minutes of a split (mirrored copies excluded).
    pub fn frames_of(&self, split: Split) -> usize {
        self.clips.iter().filter(|c| c.split == split && !c.mirrored).map(|c| c.frames).sum()
    }
}
