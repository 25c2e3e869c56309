//! A refusal before the first allocation: the volumetric tensors of one pass, estimated from
//! the configuration, against the memory the machine has available, so that an impossible
//! `model.volume_side` or batch is a clear error instead of an allocation failure deep inside
//! libtorch.

use crate::ModelError;
use preset::model::{Lifting, ModelConfig};

/// Bytes of the volumetric activations of one pass over `frame_sets` frame sets of `views`
/// views: the unprojected `[M, V, C, B^3]` volumes, their aggregate, and the V2V's finest
/// level (`v2v.widths[0]` channels, a few tensors deep), float32. A lower bound of the real peak
/// (0 for a baseline's lifting, which builds no volume).
pub fn volume_bytes(config: &ModelConfig, frame_sets: usize, views: usize) -> f64 {
    if config.lifting != Lifting::Volume {
        return 0.0;
    }
    let voxels = (config.volume_side as f64).powi(3);
    let channels = config.heatmap_channels as f64;
    let finest = config.v2v.widths.first().copied().unwrap_or(1) as f64;
    let per_set = voxels * (views as f64 * channels + channels + 4.0 * finest);
    4.0 * frame_sets as f64 * per_set
}

/// Memory the system can give without swapping, bytes (Linux `MemAvailable`; `None` where it
/// cannot be read).
pub fn available_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Refuses a configuration whose volumes for `frame_sets` frame sets of `views` views
/// cannot fit in the available memory (on the CPU; a GPU's own limit is libtorch's to report).
pub fn check_fits(config: &ModelConfig, frame_sets: usize, views: usize) -> Result<(), ModelError> {
    let needed = volume_bytes(config, frame_sets, views);
    let Some(available) = available_bytes() else {
        return Ok(());
    };
    if needed > available {
        return Err(ModelError::VolumesTooLarge {
            volume_side: config.volume_side,
            heatmap_channels: config.heatmap_channels,
            views,
            frame_sets,
            needed,
            available,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use preset::Preset;

    #[test]
    fn a_huge_cube_is_refused_and_the_presets_fit_their_estimate() {
        let preset = Preset::resolve("cpu-small", None, &[]).unwrap();
        // 16^3 voxels x (4 views x 8 + 8 + 4 x 8 channels) x 4 bytes x 4 frame sets.
        assert_eq!(volume_bytes(&preset.model, 4, 4), 4.0 * 4.0 * 4096.0 * 72.0);
        let mut huge = preset.model.clone();
        huge.volume_side = 2048;
        let error = check_fits(&huge, 4, 4).unwrap_err().to_string();
        assert!(
            error.contains("volume_side = 2048") && error.contains("GiB"),
            "{error}"
        );
        assert!(check_fits(&preset.model, 4, 4).is_ok());
    }
}
