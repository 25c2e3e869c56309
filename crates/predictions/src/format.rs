//! The per-session files a predictions folder may hold, by name (`--format`, the manifest).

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
    /// `<out>-dlc3d/<session>.csv`, beside the predictions folder `<out>`: DeepLabCut's 3D
    /// CSV.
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

    /// The file of `session` in this format for the predictions folder `out`: inside it,
    /// except the DeepLabCut-3D CSVs, which are in [`dlc3d_folder`] beside it (keypoint-MoSeq's
    /// anipose loader reads every `.csv` below the folder it is given, and takes a
    /// DeepLabCut CSV for a broken anipose table).
    pub fn path(self, out: &Path, session: &str) -> PathBuf {
        match self {
            Format::Dlc3d => dlc3d_folder(out).join(self.file(session)),
            _ => out.join(self.file(session)),
        }
    }

    /// The name of `session`'s file in this format, in the folder that holds it.
    pub fn file(self, session: &str) -> PathBuf {
        PathBuf::from(match self {
            Format::Anipose | Format::Dlc3d => format!("{session}.csv"),
            Format::Npz => format!("{session}.npz"),
            Format::Nwb => format!("{session}.nwb"),
        })
    }
}

/// The folder of the DeepLabCut-3D CSVs of the predictions folder `out`: `<out>-dlc3d` beside
/// it (`RUN/predictions-dlc3d`).
///
/// ```
/// use std::path::Path;
/// assert_eq!(
///     predictions::format::dlc3d_folder(Path::new("run/predictions")),
///     Path::new("run/predictions-dlc3d")
/// );
/// ```
pub fn dlc3d_folder(out: &Path) -> PathBuf {
    let mut name = out.file_name().unwrap_or(out.as_os_str()).to_os_string();
    name.push("-dlc3d");
    out.with_file_name(name)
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
        let out = Path::new("run/predictions");
        assert_eq!(Format::Nwb.path(out, "s01"), out.join("s01.nwb"));
        assert_eq!(
            Format::Dlc3d.path(out, "s01"),
            Path::new("run/predictions-dlc3d/s01.csv")
        );
        assert_eq!(
            Format::Anipose.path(out, "S9/Walking-1"),
            out.join("S9/Walking-1.csv")
        );
    }
}
