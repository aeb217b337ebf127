//! Human-viewable images of a sensor frame: the CARLA (CityScapes) palette for semantics,
//! CARLA's logarithmic 8-bit encoding for depth, and a colour BEV grid; written as PNG.

use std::path::Path;

use mvdata_schemas::bev::{BEV_CELLS, BEV_MAX_COUNT};
use mvdata_sim::sensors::camera::CameraImage;

use mvdata_schemas::carla::{class_rgb, depth_log_u8};

/// The semantic labels as a colour image.
pub fn semantic_rgb(image: &CameraImage) -> Vec<u8> {
    image.semantic.iter().flat_map(|c| class_rgb(*c)).collect()
}

/// The depth as an 8-bit grey image.
pub fn depth_gray(image: &CameraImage) -> Vec<u8> {
    image.depth_m.iter().map(|d| depth_log_u8(*d)).collect()
}

/// The BEV grid as colour: red for points above the split, green at ground level, the ego's
/// cell white.
pub fn bev_rgb(bev: &[u8]) -> Vec<u8> {
    let n = BEV_CELLS * BEV_CELLS;
    let scale = 255 / BEV_MAX_COUNT;
    let mut out = Vec::with_capacity(3 * n);
    for i in 0..n {
        let (below, above) = (bev[i], bev[n + i]);
        out.extend([above * scale, below * scale, 0]);
    }
    for (row, col) in [(127, 127), (127, 128), (128, 127), (128, 128)] {
        let i = 3 * (row * BEV_CELLS + col);
        out[i..i + 3].copy_from_slice(&[255, 255, 255]);
    }
    out
}

/// Encodes an 8-bit image (1 channel grey or 3 channels RGB) as PNG.
pub fn encode_png(
    width: usize,
    height: usize,
    channels: usize,
    data: &[u8],
) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width as u32, height as u32);
        encoder.set_color(if channels == 1 {
            png::ColorType::Grayscale
        } else {
            png::ColorType::Rgb
        });
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(data)?;
    }
    Ok(bytes)
}

/// Writes a PNG atomically (temporary file, then rename).
pub fn write_png(
    path: &Path,
    width: usize,
    height: usize,
    channels: usize,
    data: &[u8],
) -> std::io::Result<()> {
    let bytes = encode_png(width, height, channels, data).map_err(std::io::Error::other)?;
    mvdata_publish::write_atomic(path, &bytes)
        .map_err(|e| std::io::Error::new(e.kind(), format!("writing {}: {e}", path.display())))
}
