//! Human-viewable images of a sensor frame: the CARLA (CityScapes) palette for semantics,
//! CARLA's logarithmic 8-bit encoding for depth, and a colour BEV grid; written as PNG.

use std::io::Write;
use std::path::Path;

use super::bev::{BEV_CELLS, BEV_MAX_COUNT};
use super::camera::CameraImage;
use super::class;

/// The CARLA 0.9.12 semantic palette for the classes the scene has.
pub fn class_color(c: u8) -> [u8; 3] {
    match c {
        class::BUILDING => [70, 70, 70],
        class::POLE => [153, 153, 153],
        class::ROAD_LINE => [157, 234, 50],
        class::ROAD => [128, 64, 128],
        class::SIDEWALK => [244, 35, 232],
        class::VEHICLE => [0, 0, 142],
        class::SKY => [70, 130, 180],
        class::GROUND => [81, 0, 81],
        class::TRAFFIC_LIGHT => [250, 170, 30],
        _ => [0, 0, 0],
    }
}

/// CARLA's logarithmic depth in 8 bits: 255 x (1 + ln(d / 1000) / 5.70378), clipped.
pub fn depth_u8(depth_m: f32) -> u8 {
    let normalized = (depth_m / 1000.0).max(1e-6);
    ((1.0 + normalized.ln() / 5.70378).clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The semantic labels as a colour image.
pub fn semantic_rgb(image: &CameraImage) -> Vec<u8> {
    image
        .semantic
        .iter()
        .flat_map(|c| class_color(*c))
        .collect()
}

/// The depth as an 8-bit grey image.
pub fn depth_gray(image: &CameraImage) -> Vec<u8> {
    image.depth_m.iter().map(|d| depth_u8(*d)).collect()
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
    let tmp = path.with_extension("png.tmp");
    let mut file = fs_err::File::create(&tmp)?;
    file.write_all(&bytes)?;
    file.sync_all()?;
    fs_err::rename(&tmp, path)
}
