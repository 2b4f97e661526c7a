//! Reading real data: a grayscale PNG (8- or 16-bit) and a rig file (JSON with the fields of
//! [`StereoRig`], pixels and metres).

use std::path::Path;

use super::{DetectError, GrayImage};
use crate::StereoRig;

fn file_error(path: &Path, reason: impl std::fmt::Display) -> DetectError {
    DetectError::File {
        path: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// Reads a PNG as a grayscale image: 8-bit and 16-bit grayscale are used as they are, colour is
/// converted to luma at its own depth. A missing, truncated or non-PNG file is a
/// [`DetectError::File`].
pub fn read_png(path: &Path) -> Result<GrayImage, DetectError> {
    let bytes = std::fs::read(path).map_err(|e| file_error(path, e))?;
    let decoded = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| file_error(path, format!("not a readable PNG: {e}")))?;
    let (w, h) = (decoded.width() as usize, decoded.height() as usize);
    let sixteen = matches!(
        decoded.color(),
        image::ColorType::L16
            | image::ColorType::La16
            | image::ColorType::Rgb16
            | image::ColorType::Rgba16
    );
    if sixteen {
        GrayImage::new(w, h, decoded.into_luma16().as_raw(), 65535.0)
    } else {
        GrayImage::new(w, h, decoded.into_luma8().as_raw(), 255.0)
    }
}

/// Reads a rig file: a JSON object with `focal_px`, `left_cx_px`, `right_cx_px`, `cy_px`,
/// `baseline_m`, `width_px` and `height_px`; checks it with [`StereoRig::validate`].
pub fn read_rig(path: &Path) -> Result<StereoRig, DetectError> {
    let text = std::fs::read_to_string(path).map_err(|e| file_error(path, e))?;
    let rig: StereoRig = serde_json::from_str(&text).map_err(|e| file_error(path, e))?;
    rig.validate().map_err(|e| file_error(path, e))?;
    Ok(rig)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("handeye-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn png_round_trip_and_truncated_png() {
        let path = scratch("ramp.png");
        let ramp = image::ImageBuffer::from_fn(64, 48, |x, y| image::Luma([(x * 1000 + y) as u16]));
        ramp.save(&path).unwrap();
        let read = read_png(&path).unwrap();
        assert_eq!((read.width(), read.height()), (64, 48));
        assert!((read.data()[64 + 3] - 3001.0 / 65535.0).abs() < 1e-6);
        let bytes = std::fs::read(&path).unwrap();
        let cut = scratch("cut.png");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        let err = read_png(&cut).unwrap_err();
        assert!(matches!(err, DetectError::File { .. }), "{err}");
        assert!(err.to_string().contains("cut.png"), "{err}");
        std::fs::write(&cut, b"GIF89a not a png").unwrap();
        assert!(matches!(read_png(&cut), Err(DetectError::File { .. })));
        assert!(matches!(
            read_png(&scratch("missing.png")),
            Err(DetectError::File { .. })
        ));
    }

    #[test]
    fn rig_files_are_read_and_checked() {
        let path = scratch("rig.json");
        let rig = StereoRig::reference();
        std::fs::write(&path, serde_json::to_string(&rig).unwrap()).unwrap();
        assert_eq!(read_rig(&path).unwrap(), rig);
        std::fs::write(&path, r#"{"focal_px": 1200}"#).unwrap();
        let err = read_rig(&path).unwrap_err();
        assert!(err.to_string().contains("missing field"), "{err}");
        let mut bad = rig;
        bad.baseline_m = -0.1;
        std::fs::write(&path, serde_json::to_string(&bad).unwrap()).unwrap();
        assert!(matches!(read_rig(&path), Err(DetectError::File { .. })));
    }
}
