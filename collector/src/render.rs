//! `mvcollect render`: one frame of the sensor rig as PNG files, to look at what the model sees.

use std::path::Path;

use anyhow::{Context, Result, bail};

use mvdata_sim::Pose2;

use crate::cli::RenderArgs;
use crate::episode::{EpisodeConfig, Flow, run_episode};
use crate::preview;
use mvdata_schemas::bev::BEV_CELLS;
use mvdata_sim::sensors::rig::{RigConfig, SensorFrame, SensorRig};
use mvdata_sim::sensors::world::StaticWorld;

/// Drives, captures the frame at `after_s`, writes the PNGs; returns their paths.
pub fn render(args: &RenderArgs) -> Result<Vec<std::path::PathBuf>> {
    let profile = mvdata_schemas::catalogue()
        .iter()
        .find(|p| p.id == args.vehicle)
        .with_context(|| format!("no catalogue vehicle `{}`", args.vehicle))?
        .clone();
    let config = EpisodeConfig {
        profile: profile.clone(),
        net_file: args.world.net_file()?,
        seed: args.world.seed,
        background_vehicles: args.world.traffic,
        pedestrians: args.world.pedestrians,
        max_per_km: args.world.max_per_km,
        traffic_radius_m: args.world.traffic_radius_m,
        scenarios: mvdata_traffic::scenarios::ScenarioSettings {
            rate_per_min: args.world.scenario_rate,
        },
        route_length_m: args.world.route_length_m,
        limits: args.world.limits(),
    };
    let mut rig: Option<SensorRig> = None;
    let mut frame: Option<SensorFrame> = None;
    let capture_step = (args.after_s / mvdata_sim::STEP_LENGTH_S).round() as u64;
    run_episode(
        &config,
        &mut crate::episode::expert_driver(&profile),
        None,
        &mut |view, scene| {
            let rig = rig.get_or_insert_with(|| SensorRig {
                config: RigConfig::transfuser(&profile),
                world: StaticWorld::build(&scene.road_map, config.seed),
            });
            if view.step < capture_step {
                return Ok(Flow::Continue);
            }
            let ego = Pose2 {
                position: view.state.position_m,
                yaw_rad: view.state.yaw_rad,
            };
            let lights = scene.traffic_light_states()?;
            frame = Some(rig.capture(ego, view.nearby, &lights, view.step));
            Ok(Flow::Stop)
        },
    )?;
    let Some(frame) = frame else {
        bail!("the episode ended before {} s", args.after_s);
    };
    write_frame(&args.out, &frame)
}

/// Writes rgb.png, semantic.png, depth.png and bev.png of a frame.
pub fn write_frame(dir: &Path, frame: &SensorFrame) -> Result<Vec<std::path::PathBuf>> {
    fs_err::create_dir_all(dir)?;
    let img = &frame.image;
    let files = [
        ("rgb.png", img.width, img.height, 3, img.rgb.clone()),
        (
            "semantic.png",
            img.width,
            img.height,
            3,
            preview::semantic_rgb(img),
        ),
        (
            "depth.png",
            img.width,
            img.height,
            1,
            preview::depth_gray(img),
        ),
        (
            "bev.png",
            BEV_CELLS,
            BEV_CELLS,
            3,
            preview::bev_rgb(&frame.bev),
        ),
    ];
    let mut paths = Vec::new();
    for (name, w, h, channels, data) in files {
        let path = dir.join(name);
        preview::write_png(&path, w, h, channels, &data)
            .with_context(|| format!("writing {}", path.display()))?;
        paths.push(path);
    }
    Ok(paths)
}
