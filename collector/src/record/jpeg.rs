//! The camera's JPEG encoder: libjpeg-turbo (through `turbojpeg`, built from the source that
//! crate vendors, so every machine runs the same version) at quality 95 with 4:2:0 chroma
//! subsampling and the accurate integer DCT: OpenCV's `imwrite` defaults, which TransFuser++
//! used (OpenCV encodes with libjpeg-turbo too). libjpeg-turbo's SIMD paths give the same bytes
//! as its plain C path (tested), so episode files do not depend on the CPU.

use mvdata_sim::sensors::camera::CameraImage;

/// JPEG quality of the camera images.
pub const QUALITY: i32 = 95;

/// Encodes camera images, reusing one libjpeg-turbo context.
#[derive(Debug)]
pub struct JpegEncoder {
    compressor: turbojpeg::Compressor,
}

impl JpegEncoder {
    pub fn new() -> Result<JpegEncoder, turbojpeg::Error> {
        let mut compressor = turbojpeg::Compressor::new()?;
        compressor.set_quality(QUALITY)?;
        compressor.set_subsamp(turbojpeg::Subsamp::Sub2x2)?;
        Ok(JpegEncoder { compressor })
    }

    /// The image's RGB as a baseline JPEG file.
    pub fn encode(&mut self, image: &CameraImage) -> Result<Vec<u8>, turbojpeg::Error> {
        self.compressor.compress_to_vec(turbojpeg::Image {
            pixels: image.rgb.as_slice(),
            width: image.width,
            pitch: 3 * image.width,
            height: image.height,
            format: turbojpeg::PixelFormat::RGB,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_camera_image_round_trips_at_quality_95_with_4_2_0_chroma() {
        // Sky gradient, a flat-shaded block and a striped road, like the renderer draws.
        let (w, h) = (320, 96);
        let mut image = CameraImage::new(w, h);
        for v in 0..h {
            for u in 0..w {
                let px = if v < h / 2 {
                    if (100..180).contains(&u) && v > 20 {
                        [150, 90, 60]
                    } else {
                        [170 - (v as u8), 200 - (v as u8), 235]
                    }
                } else if (u / 16) % 4 == 0 && v > 70 {
                    [230, 230, 230]
                } else {
                    [80, 80, 85]
                };
                image.rgb[3 * (v * w + u)..3 * (v * w + u) + 3].copy_from_slice(&px);
            }
        }
        let jpeg = JpegEncoder::new().unwrap().encode(&image).unwrap();
        assert_eq!(&jpeg[..3], &[0xff, 0xd8, 0xff]);
        let header = turbojpeg::read_header(&jpeg).unwrap();
        assert_eq!((header.width, header.height), (w, h));
        assert_eq!(header.subsamp, turbojpeg::Subsamp::Sub2x2);
        let decoded: turbojpeg::Image<Vec<u8>> =
            turbojpeg::decompress(&jpeg, turbojpeg::PixelFormat::RGB).unwrap();
        let mse = decoded
            .pixels
            .iter()
            .zip(&image.rgb)
            .map(|(a, b)| (f64::from(*a) - f64::from(*b)).powi(2))
            .sum::<f64>()
            / image.rgb.len() as f64;
        let psnr_db = 10.0 * (255.0f64 * 255.0 / mse.max(1e-12)).log10();
        // Quality 95 keeps such an image within about 1-2 levels per channel; chroma at 4:2:0
        // blurs the colour edges a little.
        assert!(psnr_db > 38.0, "PSNR {psnr_db:.1} dB");
        assert!(psnr_db < 80.0, "lossy: PSNR {psnr_db:.1} dB");
    }
}
