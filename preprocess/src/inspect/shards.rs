//! Training samples as a Rerun recording: what the trainer sees, one sample per step of the
//! `sample` timeline: the image, the BEV grid with the waypoint labels and target point, the
//! normalised physics vector with its mask and dimension names, speed, command and control.

use std::path::{Path, PathBuf};

use super::style::{self, TARGET_COLOR, WAYPOINT_COLOR};
use super::{InspectError, Sink};
use crate::index::DatasetIndex;
use crate::sample::Sample;
use crate::shard;

/// Samples `first..first + count` of one split, numbered across its shards in index order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SampleRange {
    pub split: String,
    pub first: usize,
    pub count: usize,
}

mod paths {
    pub const RGB: &str = "sample/rgb";
    pub const DEPTH: &str = "sample/depth";
    pub const SEMANTIC: &str = "sample/semantic";
    pub const BEV_GRID: &str = "sample/bev/grid";
    pub const BEV_IMAGE: &str = "sample/bev/image";
    pub const BEV_WAYPOINTS: &str = "sample/bev/image/waypoints";
    pub const BEV_TARGET: &str = "sample/bev/image/target_point";
    pub const EGO: &str = "sample/ego";
    pub const EGO_WAYPOINTS: &str = "sample/ego/waypoints";
    pub const EGO_TARGET: &str = "sample/ego/target_point";
    pub const PHYSICS: &str = "sample/physics/normalised";
    pub const PHYSICS_MASK: &str = "sample/physics/mask";
    pub const PHYSICS_TABLE: &str = "sample/physics/table";
    pub const INFO: &str = "sample/info";
    pub const SPEED: &str = "sample/plots/speed_mps";
    pub const THROTTLE: &str = "sample/plots/control/throttle";
    pub const STEER: &str = "sample/plots/control/steer";
    pub const BRAKE: &str = "sample/plots/control/brake";
}

/// One shard of the split, as index.json lists it.
struct ShardEntry {
    path: PathBuf,
    index_path: PathBuf,
    samples: usize,
}

/// Logs the samples of `range` from the dataset at `dataset` (a directory with index.json);
/// returns how many were logged.
pub fn log_samples(
    dataset: &Path,
    range: &SampleRange,
    sink: &Sink,
) -> Result<usize, InspectError> {
    let input = |what: String| InspectError::Input {
        path: dataset.join("index.json"),
        what,
    };
    let index_bytes = std::fs::read(dataset.join("index.json")).map_err(|e| InspectError::Io {
        path: dataset.join("index.json"),
        source: e,
    })?;
    let index: DatasetIndex = serde_json::from_slice(&index_bytes)
        .map_err(|e| input(format!("not an mvprep dataset index: {e}")))?;
    let split = index.splits.get(&range.split).ok_or_else(|| {
        let known: Vec<&String> = index.splits.keys().collect();
        input(format!(
            "no split {:?} (the dataset has {known:?})",
            range.split
        ))
    })?;
    let shards: Vec<ShardEntry> = split
        .shards
        .iter()
        .map(|s| ShardEntry {
            path: dataset.join(&s.path),
            index_path: dataset.join(&s.index_path),
            samples: s.samples as usize,
        })
        .collect();
    let names = &index.physics.dimension_names;
    let total: usize = shards.iter().map(|s| s.samples).sum();
    if range.first >= total || range.count == 0 {
        return Err(input(format!(
            "split {:?} has {total} samples: no sample {}",
            range.split, range.first
        )));
    }
    let last = (range.first + range.count).min(total);
    let id = format!(
        "{}-{}-{}-{}",
        dataset
            .file_name()
            .map_or_else(|| "shards".into(), |n| n.to_string_lossy().into_owned()),
        range.split,
        range.first,
        last - 1
    );
    super::record(sink, &id, blueprint(), |rec| {
        log_statics(rec)?;
        let mut k = 0;
        for entry in &shards {
            for local in 0..entry.samples {
                if (range.first..last).contains(&k) {
                    let sample = shard::read_sample(&entry.path, &entry.index_path, local)
                        .map_err(|e| InspectError::Input {
                            path: entry.path.clone(),
                            what: format!("sample {local}: {e}"),
                        })?;
                    rec.set_time_sequence("sample", k as i64);
                    log_sample(rec, &sample, names)?;
                }
                k += 1;
            }
        }
        Ok(last - range.first)
    })
}

fn blueprint() -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        BarChartView, Blueprint, Horizontal, Spatial2DView, Spatial3DView, Tabs, TextDocumentView,
        TimeSeriesView, Vertical,
    };
    Blueprint::new(
        Horizontal::new([
            Vertical::new([
                Spatial2DView::new("camera").with_origin(paths::RGB).into(),
                Horizontal::new([
                    Spatial2DView::new("BEV LiDAR with labels")
                        .with_origin(paths::BEV_IMAGE)
                        .into(),
                    Spatial3DView::new("ego frame")
                        .with_origin(paths::EGO)
                        .into(),
                ])
                .into(),
            ])
            .into(),
            Vertical::new([
                BarChartView::new("physics (normalised)")
                    .with_origin(paths::PHYSICS)
                    .into(),
                BarChartView::new("physics mask")
                    .with_origin(paths::PHYSICS_MASK)
                    .into(),
                Tabs::new([
                    TextDocumentView::new("sample")
                        .with_origin(paths::INFO)
                        .into(),
                    TextDocumentView::new("physics table")
                        .with_origin(paths::PHYSICS_TABLE)
                        .into(),
                ])
                .into(),
                TimeSeriesView::new("speed and control")
                    .with_origin("sample/plots")
                    .into(),
            ])
            .into(),
        ])
        .with_column_shares([3.0, 2.0]),
    )
}

fn log_statics(rec: &rerun::RecordingStream) -> Result<(), InspectError> {
    let r = InspectError::rerun;
    rec.log_static(paths::EGO, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
        .map_err(r)?;
    rec.log_static(paths::SEMANTIC, &style::semantic_classes())
        .map_err(r)?;
    rec.log_static(
        "sample/ego/origin",
        &rerun::Points3D::new([[0.0f32, 0.0, 0.0]])
            .with_labels(["ego"])
            .with_radii([0.3]),
    )
    .map_err(r)?;
    Ok(())
}

fn log_sample(
    rec: &rerun::RecordingStream,
    s: &Sample,
    names: &[String],
) -> Result<(), InspectError> {
    let r = InspectError::rerun;
    let log = |path: &str, what: &dyn rerun::AsComponents| rec.log(path, what).map_err(r);
    if let Some(jpeg) = &s.rgb_jpeg {
        log(
            paths::RGB,
            &rerun::EncodedImage::from_file_contents(jpeg.clone())
                .with_media_type(rerun::MediaType::JPEG),
        )?;
    }
    log(paths::BEV_GRID, &style::bev_tensor(&s.lidar_bev.data))?;
    log(paths::BEV_IMAGE, &style::bev_image(&s.lidar_bev.data))?;
    let waypoints: Vec<[f32; 2]> = s
        .waypoints
        .as_f32()
        .chunks_exact(2)
        .map(|w| [w[0], w[1]])
        .collect();
    let target = s.target_point.as_f32();
    let target = [
        target.first().copied().unwrap_or(0.0),
        target.get(1).copied().unwrap_or(0.0),
    ];
    log(
        paths::BEV_WAYPOINTS,
        &rerun::Points2D::new(waypoints.iter().map(|w| style::bev_pixel(*w)))
            .with_colors([WAYPOINT_COLOR])
            .with_radii([1.5]),
    )?;
    log(
        paths::BEV_TARGET,
        &rerun::Points2D::new([style::bev_pixel(target)])
            .with_colors([TARGET_COLOR])
            .with_radii([3.0])
            .with_labels([format!("target: {}", style::command_name(s.command))]),
    )?;
    log(
        paths::EGO_WAYPOINTS,
        &rerun::LineStrips3D::new([std::iter::once([0.0, 0.0, 0.0])
            .chain(waypoints.iter().map(|w| [w[0], w[1], 0.0]))
            .collect::<Vec<_>>()])
        .with_colors([WAYPOINT_COLOR]),
    )?;
    log(
        paths::EGO_TARGET,
        &rerun::Points3D::new([[target[0], target[1], 0.0]])
            .with_colors([TARGET_COLOR])
            .with_radii([0.5]),
    )?;
    let physics = s.physics.as_f32();
    log(
        paths::PHYSICS,
        &rerun::BarChart::new(rerun::TensorData::new(
            vec![physics.len() as u64],
            rerun::TensorBuffer::F32(physics.clone().into()),
        )),
    )?;
    log(
        paths::PHYSICS_MASK,
        &rerun::BarChart::new(rerun::TensorData::new(
            vec![s.physics_mask.data.len() as u64],
            rerun::TensorBuffer::U8(s.physics_mask.data.clone().into()),
        )),
    )?;
    log(
        paths::PHYSICS_TABLE,
        &rerun::TextDocument::from_markdown(physics_table(s, names)),
    )?;
    if let Some(depth) = &s.depth
        && let [h, w] = depth.shape[..]
    {
        log(
            paths::DEPTH,
            &rerun::DepthImage::new(
                depth.data.clone(),
                rerun::ImageFormat::depth([w, h], rerun::ChannelDatatype::F32),
            )
            .with_meter(1.0)
            .with_depth_range([0.0, 100.0]),
        )?;
    }
    if let Some(semantic) = &s.semantic
        && let [h, w] = semantic.shape[..]
    {
        log(
            paths::SEMANTIC,
            &rerun::SegmentationImage::new(
                semantic.data.clone(),
                rerun::ImageFormat::segmentation([w, h], rerun::ChannelDatatype::U8),
            ),
        )?;
    }
    let control = s.control.as_f32();
    log(paths::SPEED, &rerun::Scalars::single(f64::from(s.speed)))?;
    for (path, value) in [paths::THROTTLE, paths::STEER, paths::BRAKE]
        .into_iter()
        .zip(&control)
    {
        log(path, &rerun::Scalars::single(f64::from(*value)))?;
    }
    let info = format!(
        "| | |\n|---|---|\n| vehicle | {} |\n| episode | {} |\n| frame | {} |\n| time | {:.2} s |\n\
         | speed | {:.2} m/s |\n| command | {} ({}) |\n| control (throttle, steer, brake) | {:?} |\n\
         | target point | ({:.2}, {:.2}) m |\n| waypoints | {:?} |\n",
        s.vehicle,
        s.episode,
        s.frame,
        s.time_s,
        s.speed,
        s.command,
        style::command_name(s.command),
        control,
        target[0],
        target[1],
        waypoints,
    );
    log(paths::INFO, &rerun::TextDocument::from_markdown(info))
}

fn physics_table(s: &Sample, names: &[String]) -> String {
    use std::fmt::Write;
    let normalised = s.physics.as_f32();
    let raw = s.physics_raw.as_f32();
    let mut md =
        String::from("| # | dimension | raw | normalised | mask |\n|---|---|---|---|---|\n");
    for (i, value) in normalised.iter().enumerate() {
        let _ = writeln!(
            md,
            "| {i} | {} | {:.4} | {value:.4} | {} |",
            names.get(i).map_or("?", String::as_str),
            raw.get(i).copied().unwrap_or(f32::NAN),
            s.physics_mask.data.get(i).copied().unwrap_or(0),
        );
    }
    md
}
