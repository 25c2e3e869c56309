//! A dataset restricted to some of its cameras (`OpenOptions::cameras`): to train on a subset
//! of the views, or to leave out a camera that is broken or badly calibrated. Every session
//! keeps the named cameras' calibrations and frames, in the rig's order, and nothing else
//! sees the others.

use crate::dataset::Dataset;
use crate::error::DataError;

impl Dataset {
    /// Keeps only the cameras called `names` (at least 2, each once, each in every session's
    /// rig), in rig order, in the dataset and every session. An error names the camera that
    /// is unknown or given twice, with the cameras there are.
    pub fn keep_cameras(&mut self, names: &[String]) -> Result<(), DataError> {
        let known = || self.rig.names().join(", ");
        if let Some((i, twice)) = names
            .iter()
            .enumerate()
            .find(|(i, n)| names[..*i].contains(n))
        {
            return Err(DataError::setting(
                "cameras",
                format!(
                    "camera {twice} is given twice (at {} and {})",
                    names.iter().position(|n| n == twice).unwrap_or(0) + 1,
                    i + 1
                ),
            ));
        }
        if names.len() < 2 {
            return Err(DataError::setting(
                "cameras",
                format!(
                    "at least 2 cameras are needed to see in 3D, got {} (the cameras: {})",
                    names.len(),
                    known()
                ),
            ));
        }
        let wanted: Vec<&str> = names.iter().map(String::as_str).collect();
        let rig = self.rig.subset(&wanted).map_err(|unknown| {
            DataError::setting(
                "cameras",
                format!("no camera called {} (the cameras: {})", unknown.0, known()),
            )
        })?;
        for session in &mut self.sessions {
            let kept: Vec<usize> = (0..session.rig.len())
                .filter(|&v| wanted.contains(&session.rig.cameras()[v].name.as_str()))
                .collect();
            session.rig = session.rig.subset(&wanted).map_err(|unknown| {
                DataError::session(&session.name, format!("has no camera called {}", unknown.0))
            })?;
            session.source = session.source.views(&kept);
        }
        self.rig = rig;
        Ok(())
    }
}
