//! The per-session files a predictions folder may hold, by name (`--format`, the manifest).

use crate::DLC3D_FOLDER;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A per-session file `predict` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// `<session>.csv`: the anipose pose-3d CSV (`score` = confidence).
    Anipose,
    /// `<session>.npz`: the keypoint archive, with confidence.
    Npz,
    /// `<session>.nwb`: NWB 2 with the ndx-pose extension.
    Nwb,
    /// `dlc3d/<session>.csv`: DeepLabCut's 3D CSV.
    Dlc3d,
}

impl Format {
    /// Every format, in the order they are listed.
    pub const ALL: [Format; 4] = [Format::Anipose, Format::Npz, Format::Nwb, Format::Dlc3d];
    /// What `predict` writes unless told otherwise (what `evaluate` and `report` read).
    pub const DEFAULT: [Format; 2] = [Format::Anipose, Format::Npz];

    /// The name on the command line and in the manifest.
    pub fn name(self) -> &'static str {
        match self {
            Format::Anipose => "anipose",
            Format::Npz => "npz",
            Format::Nwb => "nwb",
            Format::Dlc3d => "dlc3d",
        }
    }

    /// The file of `session` in this format, relative to the predictions folder.
    pub fn file(self, session: &str) -> PathBuf {
        match self {
            Format::Anipose => PathBuf::from(format!("{session}.csv")),
            Format::Npz => PathBuf::from(format!("{session}.npz")),
            Format::Nwb => PathBuf::from(format!("{session}.nwb")),
            Format::Dlc3d => Path::new(DLC3D_FOLDER).join(format!("{session}.csv")),
        }
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Format {
    type Err = String;

    /// `anipose`, `npz`, `nwb` or `dlc3d` (any case; `dlc` and `dlc-3d` also name DLC-3D).
    fn from_str(text: &str) -> Result<Format, String> {
        match text.trim().to_lowercase().as_str() {
            "anipose" | "csv" | "pose3d" => Ok(Format::Anipose),
            "npz" => Ok(Format::Npz),
            "nwb" => Ok(Format::Nwb),
            "dlc3d" | "dlc" | "dlc-3d" | "deeplabcut" => Ok(Format::Dlc3d),
            _ => Err(format!(
                "unknown format {text:?}: expected one of anipose, npz, nwb, dlc3d"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_parse_by_name_and_name_their_files() {
        for format in Format::ALL {
            assert_eq!(format.name().parse::<Format>(), Ok(format));
            assert_eq!(format.to_string(), format.name());
        }
        assert_eq!(" DLC ".parse::<Format>(), Ok(Format::Dlc3d));
        let error = "parquet".parse::<Format>().unwrap_err();
        assert!(
            error.contains("parquet") && error.contains("dlc3d"),
            "{error}"
        );
        assert_eq!(Format::Nwb.file("s01"), PathBuf::from("s01.nwb"));
        assert_eq!(
            Format::Dlc3d.file("s01"),
            Path::new("dlc3d").join("s01.csv")
        );
        assert_eq!(
            Format::Anipose.file("S9/Walking-1"),
            PathBuf::from("S9/Walking-1.csv")
        );
    }
}
