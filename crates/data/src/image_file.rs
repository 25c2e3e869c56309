//! Checking a frame file's structure without decoding its pixels: a PNG's chunks and their
//! CRC-32 up to `IEND`, a JPEG's start and end markers, other formats by their header. What
//! `data info` runs over every image frame, so that a cut or damaged file is named before
//! training reads it. The `image` crate decodes pixels to find such damage; walking the
//! chunks is a few lines and costs no decoding.

use std::path::Path;

/// The size `[width, height]` of an image file from its header, once its structure is
/// checked without decoding the pixels: a PNG's signature, `IHDR`, every chunk's length and
/// CRC-32 up to `IEND` (a cut or empty file fails); a JPEG's start and end markers; other
/// formats by their header only.
pub fn check_image_file(path: &Path) -> Result<[u32; 2], String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read: {e}"))?;
    if bytes.is_empty() {
        return Err("empty file (0 bytes)".into());
    }
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match extension.as_deref() {
        Some("png") => png_size(&bytes),
        Some("jpg" | "jpeg") => {
            if !bytes.starts_with(&[0xff, 0xd8]) {
                return Err("not a JPEG (no start-of-image marker)".into());
            }
            let end = bytes.iter().rposition(|&b| b != 0).unwrap_or(0);
            if end < 1 || bytes[end - 1..=end] != [0xff, 0xd9] {
                return Err("truncated JPEG (no end-of-image marker)".into());
            }
            header_size(&bytes)
        }
        _ => header_size(&bytes),
    }
}

fn header_size(bytes: &[u8]) -> Result<[u32; 2], String> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| format!("not a readable image: {e}"))?;
    Ok([w, h])
}

/// A PNG's size after walking its chunks (see [`check_image_file`]).
fn png_size(bytes: &[u8]) -> Result<[u32; 2], String> {
    const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    if !bytes.starts_with(&SIGNATURE) {
        return Err("not a PNG (no PNG signature)".into());
    }
    let mut pos = SIGNATURE.len();
    let mut size = None;
    let mut image_data = false;
    loop {
        let Some(header) = bytes.get(pos..pos + 8) else {
            return Err(format!(
                "truncated PNG: cut at byte {}, before its IEND chunk",
                bytes.len()
            ));
        };
        let length = u32::from_be_bytes([header[0], header[1], header[2], header[3]]) as usize;
        let kind = [header[4], header[5], header[6], header[7]];
        let end = pos + 8 + length + 4;
        let Some(chunk) = bytes.get(pos + 4..end) else {
            return Err(format!(
                "truncated PNG: cut at byte {}, inside its {} chunk (bytes {pos} to {end})",
                bytes.len(),
                String::from_utf8_lossy(&kind)
            ));
        };
        let (body, crc) = chunk.split_at(4 + length);
        if crc32fast::hash(body) != u32::from_be_bytes([crc[0], crc[1], crc[2], crc[3]]) {
            return Err(format!(
                "damaged PNG: the {} chunk at byte {pos} fails its CRC check",
                String::from_utf8_lossy(&kind)
            ));
        }
        match &kind {
            b"IHDR" if length >= 8 && size.is_none() => {
                let w = u32::from_be_bytes([body[4], body[5], body[6], body[7]]);
                let h = u32::from_be_bytes([body[8], body[9], body[10], body[11]]);
                if w == 0 || h == 0 {
                    return Err(format!("PNG of size {w}x{h}"));
                }
                size = Some([w, h]);
            }
            b"IDAT" => image_data = true,
            b"IEND" => break,
            _ => {}
        }
        if size.is_none() {
            return Err("damaged PNG: the first chunk is not IHDR".into());
        }
        pos = end;
    }
    match size {
        Some(size) if image_data => Ok(size),
        Some(_) => Err("damaged PNG: no image data (IDAT chunk)".into()),
        None => Err("damaged PNG: no IHDR chunk".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn png(dir: &Path, name: &str, w: u32, h: u32) -> PathBuf {
        let path = dir.join(name);
        crate::project::write_png(&image::RgbImage::new(w, h), &path).unwrap();
        path
    }

    #[test]
    fn whole_frames_give_their_size_and_damaged_ones_say_how() {
        let dir = tempfile::tempdir().unwrap();
        let good = png(dir.path(), "a.png", 40, 30);
        assert_eq!(check_image_file(&good), Ok([40, 30]));
        let bytes = std::fs::read(&good).unwrap();
        let cut = dir.path().join("cut.png");
        for length in [0, 7, 20, 40, bytes.len() - 1] {
            std::fs::write(&cut, &bytes[..length]).unwrap();
            let problem = check_image_file(&cut).unwrap_err();
            assert!(
                problem.contains("truncated")
                    || problem.contains("empty")
                    || problem.contains("not a PNG"),
                "{length}: {problem}"
            );
        }
        let mut flipped = bytes.clone();
        let middle = flipped.len() / 2;
        flipped[middle] ^= 0x40;
        std::fs::write(&cut, &flipped).unwrap();
        assert!(check_image_file(&cut).unwrap_err().contains("CRC"));
        let text = dir.path().join("text.png");
        std::fs::write(&text, "not an image").unwrap();
        assert!(check_image_file(&text).unwrap_err().contains("not a PNG"));
    }
}
