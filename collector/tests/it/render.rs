//! `mvcollect render` writes four PNGs that decode to the rig's sizes and show the road.

use std::process::Command;

fn decode(path: &std::path::Path) -> (u32, u32, png::ColorType, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, info.color_type, buf)
}

#[test]
fn render_writes_camera_and_bev_pngs() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mvcollect"))
        .args(["render", "--after-s", "3", "--traffic", "20", "--out"])
        .arg(dir.path())
        .arg("--town-cache")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let listed: Vec<&str> = std::str::from_utf8(&out.stdout).unwrap().lines().collect();
    assert_eq!(listed.len(), 4);
    let (w, h, color, rgb) = decode(&dir.path().join("rgb.png"));
    assert_eq!((w, h, color), (1024, 256, png::ColorType::Rgb));
    assert!(rgb.iter().any(|b| *b != rgb[0]));
    let (w, h, _, semantic) = decode(&dir.path().join("semantic.png"));
    assert_eq!((w, h), (1024, 256));
    // The ego stands on a road: the bottom-centre pixel has the road colour.
    let i = 3 * (255 * 1024 + 512);
    assert_eq!(&semantic[i..i + 3], &[128, 64, 128]);
    let (w, h, color, _) = decode(&dir.path().join("depth.png"));
    assert_eq!((w, h, color), (1024, 256, png::ColorType::Grayscale));
    let (w, h, _, bev) = decode(&dir.path().join("bev.png"));
    assert_eq!((w, h), (256, 256));
    // Ground returns around the ego (green channel).
    assert!(bev.chunks(3).filter(|p| p[1] > 0).count() > 1000);
}
