//! The file encodings of the TransFuser++ layout: 8-bit grey PNG, LAZ point clouds and gzipped
//! JSON, each deterministic (no dates, fixed settings).

use std::io::Write;
use std::path::Path;

/// Writes an 8-bit single-channel PNG.
pub fn write_gray_png(path: &Path, width: u32, height: u32, pixels: &[u8]) -> std::io::Result<()> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = png::Encoder::new(file, width, height);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(pixels)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

/// Writes points (x, y, z, m) as LAZ, point format 0, scale 0.001, offset = the minimum of
/// each coordinate, as TransFuser++'s data agent does with laspy.
pub fn write_laz(path: &Path, points: &[[f64; 3]]) -> std::io::Result<()> {
    let mut min = [0.0f64; 3];
    for (axis, m) in min.iter_mut().enumerate() {
        *m = points.iter().map(|p| p[axis]).fold(f64::INFINITY, f64::min);
        if !m.is_finite() {
            *m = 0.0;
        }
    }
    let mut builder = las::Builder::from((1, 2));
    let mut format = las::point::Format::new(0).map_err(std::io::Error::other)?;
    format.is_compressed = true;
    builder.point_format = format;
    builder.generating_software = format!("mvdata mvprep {}", env!("CARGO_PKG_VERSION"));
    builder.system_identifier = "mvdata".into();
    let transform = |offset: f64| las::Transform {
        scale: 0.001,
        offset,
    };
    builder.transforms = las::Vector {
        x: transform(min[0]),
        y: transform(min[1]),
        z: transform(min[2]),
    };
    let header = builder.into_header().map_err(std::io::Error::other)?;
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut writer = las::Writer::new(file, header).map_err(std::io::Error::other)?;
    for p in points {
        writer
            .write_point(las::Point {
                x: p[0],
                y: p[1],
                z: p[2],
                ..Default::default()
            })
            .map_err(std::io::Error::other)?;
    }
    writer.close().map_err(std::io::Error::other)
}

/// Writes a value as gzipped JSON (no file name or time in the gzip header).
pub fn write_json_gz(path: &Path, value: &impl serde::Serialize) -> std::io::Result<()> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut gz = flate2::GzBuilder::new()
        .mtime(0)
        .write(file, flate2::Compression::default());
    serde_json::to_writer(&mut gz, value).map_err(std::io::Error::other)?;
    gz.finish()?.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laz_round_trips_at_a_millimetre() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.laz");
        let points = [[1.0, -2.5, 0.3], [30.1234, 4.0, -1.0], [-60.0, 0.0005, 2.0]];
        write_laz(&path, &points).unwrap();
        let mut reader = las::Reader::from_path(&path).unwrap();
        assert_eq!(reader.header().number_of_points(), 3);
        assert!(reader.header().point_format().is_compressed);
        assert_eq!(reader.header().transforms().x.offset, -60.0);
        let data = reader.read_all().unwrap();
        let read: Vec<[f64; 3]> = data
            .x()
            .zip(data.y())
            .zip(data.z())
            .map(|((x, y), z)| [x, y, z])
            .collect();
        assert_eq!(read.len(), 3);
        for (a, b) in points.iter().zip(&read) {
            for axis in 0..3 {
                assert!((a[axis] - b[axis]).abs() <= 5e-4, "{a:?} read as {b:?}");
            }
        }
        let again = dir.path().join("q.laz");
        write_laz(&again, &points).unwrap();
        assert_eq!(
            std::fs::read(&path).unwrap(),
            std::fs::read(&again).unwrap()
        );
    }
}
