//! The sizes of a dataset as the network sees it, and Bandai-Namco's: what benchmarks and
//! profiling examples build the real network with when they do not load the data. A real-data
//! test checks the constant against `$STYLEMOTION_DATA`, so it cannot drift from the data.

/// Rotation channels (6 per animated joint) and the label counts a dataset gives the network.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DatasetSizes {
    pub rotation_channels: usize,
    pub contents: usize,
    pub styles: usize,
}

/// Bandai-Namco Research Motion datasets 1 and 2 as `../shared/data/bandai-namco` holds them
/// (21 animated joints; 21 contents with the raise-up gestures; 19 styles).
pub const BANDAI_NAMCO: DatasetSizes = DatasetSizes { rotation_channels: 126, contents: 21, styles: 19 };
