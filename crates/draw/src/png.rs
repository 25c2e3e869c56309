//! PNG output: a picture encoded (the encoder's default settings, as `image` writes them) and
//! written atomically, so that a reader never sees half a picture under its final name.

use image::{ImageEncoder, RgbImage};
use std::path::{Path, PathBuf};

/// Why a picture could not be saved.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// The picture could not be encoded.
    #[error("{}: {source}", path.display())]
    Encode {
        /// The file it was for.
        path: PathBuf,
        /// The encoder's error.
        #[source]
        source: image::ImageError,
    },
    /// The file could not be written.
    #[error(transparent)]
    Write(#[from] files::WriteError),
}

/// Writes `image` as PNG to `path` atomically.
pub fn save_png(image: &RgbImage, path: &Path) -> Result<(), PngError> {
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|source| PngError::Encode {
            path: path.to_path_buf(),
            source,
        })?;
    files::write_atomic(path, &bytes)?;
    Ok(())
}
