//! Split lists: each dataset's own files naming its training, validation and test sequences
//! (RoNIN `lists/list_{train,val,test_seen,test_unseen}.txt`, RIDI and TLIO
//! `{train,val,test}_list.txt` in the dataset root), one sequence name a line.
//!
//! [`split_list`] reads a dataset root's list and resolves every name to its sequence folder.
//! Names that are not on disk (the public RoNIN release lacks about half its sequences) are
//! returned as [`MissingSequence`]s, each with its list line, so that the caller decides:
//! [`SplitList::require_all`] turns any of them into an error.

use std::path::Path;

pub use super::lists::{MissingSequence, Split, SplitList};

use super::detect::Format;
use super::{ridi, ronin, tlio};
use crate::{Error, Result};

/// The split list of the dataset of `format` under `root`, with each name resolved.
pub fn split_list(format: Format, root: &Path, split: Split) -> Result<SplitList> {
    match format {
        Format::Ronin => ronin::split_list(root, split),
        Format::Ridi => ridi::split_list(root, split),
        Format::Tlio => tlio::split_list(root, split),
        Format::Oxiod
        | Format::Euroc
        | Format::Tumvi
        | Format::Advio
        | Format::Phone
        | Format::SensorLogger
        | Format::Phyphox => Err(Error::Unsupported(format!(
            "no split lists are read for {} (RoNIN, RIDI and TLIO have them)",
            format.dataset_name()
        ))),
    }
}
