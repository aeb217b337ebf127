//! PNG plots of a physics signature (`mvcollect evaluate --signature --plot DIR`): each
//! vehicle's speed over time on the route every vehicle drove, and its measured launch and
//! braking against what its profile predicts. Drawn with plotters into memory, with the DejaVu
//! font embedded (no system font is needed), and written atomically.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::signature::{EpisodeSignature, SignatureReport, VehicleSignature};

/// Width and height of every plot, pixels.
const SIZE_PX: (u32, u32) = (1400, 820);
/// The speed plot's time axis: 20 Hz steps.
const STEP_S: f64 = 0.05;

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{path}: {message}")]
    Draw { path: PathBuf, message: String },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: encoding the PNG: {source}")]
    Png {
        path: PathBuf,
        source: png::EncodingError,
    },
}

/// The plots' file names, in the order [`write_plots`] writes them.
pub const PLOT_FILES: [&str; 3] = ["speed.png", "launch.png", "braking.png"];

/// Writes the three plots into `dir` (created if missing); returns their paths.
pub fn write_plots(
    dir: &Path,
    report: &SignatureReport,
    episodes: &[EpisodeSignature],
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    register_fonts();
    let paths: Vec<PathBuf> = PLOT_FILES.iter().map(|f| dir.join(f)).collect();
    let colours = colours_by_power(&report.vehicles);
    write_png(&paths[0], |area| {
        speed_plot(area, report, episodes, &colours)
    })?;
    let launch = Scatter {
        title: format!(
            "Launch: best 1 s mean acceleration from below 8 m/s (Spearman {})",
            rho(report.rho_launch)
        ),
        x_label: "predicted launch at the controller's throttle cap, m/s²",
        y_label: "measured launch, m/s²",
        points: points(report, |v| {
            Some((v.capability.launch_at_cap_mps2, v.launch_accel_mps2?))
        }),
        same_quantity: true,
    };
    write_png(&paths[1], |area| scatter_plot(area, &launch, &colours))?;
    let braking = Scatter {
        title: format!(
            "Braking: best 1 s mean deceleration of a planned stop (Spearman {})",
            rho(report.rho_braking)
        ),
        x_label: "brake capacity of the profile, m/s²",
        y_label: "measured braking, m/s²",
        points: points(report, |v| {
            Some((v.capability.brake_mps2, v.braking_decel_mps2?))
        }),
        same_quantity: false,
    };
    write_png(&paths[2], |area| scatter_plot(area, &braking, &colours))?;
    Ok(paths)
}

fn register_fonts() {
    static FONTS: Once = Once::new();
    FONTS.call_once(|| {
        // The embedded font is a valid TrueType file: registering it cannot fail.
        let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

fn rho(value: Option<f64>) -> String {
    value.map_or("-".to_owned(), |r| format!("{r:.2}"))
}

/// The vehicle id without the `vehicle.` prefix.
fn short(id: &str) -> &str {
    id.strip_prefix("vehicle.").unwrap_or(id)
}

/// A colour per vehicle (in the report's order), from red (lowest power-to-mass) to blue.
fn colours_by_power(vehicles: &[VehicleSignature]) -> Vec<RGBColor> {
    let mut order: Vec<usize> = (0..vehicles.len()).collect();
    order.sort_by(|&a, &b| {
        let power = |k: usize| vehicles[k].capability.power_to_mass_w_per_kg;
        power(a).total_cmp(&power(b))
    });
    let mut colours = vec![RGBColor(0, 0, 0); vehicles.len()];
    let last = vehicles.len().saturating_sub(1).max(1) as f64;
    for (rank, &k) in order.iter().enumerate() {
        let (r, g, b) = HSLColor(0.66 * rank as f64 / last, 0.75, 0.42).rgb();
        colours[k] = RGBColor(r, g, b);
    }
    colours
}

/// Draws into an RGB buffer and writes it as a PNG, through a temporary file renamed into place.
fn write_png(
    path: &Path,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> DrawResult,
) -> Result<(), PlotError> {
    let (w, h) = SIZE_PX;
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let area = BitMapBackend::with_buffer(&mut rgb, SIZE_PX).into_drawing_area();
        draw(&area)
            .and_then(|()| area.present().map_err(|e| e.to_string()))
            .map_err(|message| PlotError::Draw {
                path: path.to_path_buf(),
                message,
            })?;
    }
    let tmp = path.with_extension("png.partial");
    let io = |source| PlotError::Io {
        path: tmp.clone(),
        source,
    };
    let file = std::fs::File::create(&tmp).map_err(io)?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let png_error = |source| PlotError::Png {
        path: path.to_path_buf(),
        source,
    };
    let mut writer = encoder.write_header().map_err(png_error)?;
    writer.write_image_data(&rgb).map_err(png_error)?;
    writer.finish().map_err(png_error)?;
    std::fs::rename(&tmp, path).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

type DrawResult = Result<(), String>;

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Speed over time of each vehicle on the first route of the plan (the route all of them drove).
fn speed_plot(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    report: &SignatureReport,
    episodes: &[EpisodeSignature],
    colours: &[RGBColor],
) -> DrawResult {
    let traces: Vec<(usize, &EpisodeSignature)> = report
        .vehicles
        .iter()
        .enumerate()
        .filter_map(|(k, v)| {
            let e = episodes
                .iter()
                .find(|e| e.vehicle == v.vehicle && e.route_index == 0)?;
            Some((k, e))
        })
        .collect();
    let end_s = traces
        .iter()
        .map(|(_, e)| e.speed_mps.len() as f64 * STEP_S)
        .fold(1.0, f64::max);
    let top_mps = traces
        .iter()
        .flat_map(|(_, e)| e.speed_mps.iter().map(|&s| f64::from(s)))
        .fold(1.0, f64::max)
        * 1.08;
    let (chart_area, legend_area) = area.split_horizontally(SIZE_PX.0 - 300);
    let mut chart = ChartBuilder::on(&chart_area)
        .caption(
            "Speed on route 0, every vehicle (colour: power-to-mass, red low, blue high)",
            ("sans-serif", 22),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..end_s, 0.0..top_mps)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("time, s")
        .y_desc("speed, m/s")
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    for &(k, e) in &traces {
        let points = e
            .speed_mps
            .iter()
            .enumerate()
            .map(|(i, &s)| (i as f64 * STEP_S, f64::from(s)));
        chart
            .draw_series(LineSeries::new(points, colours[k].stroke_width(2)))
            .map_err(err)?;
    }
    // The legend: one line per vehicle, in the report's order.
    let line_px = ((SIZE_PX.1 as i32 - 40) / traces.len().max(1) as i32).clamp(10, 24);
    for (row, &(k, _)) in traces.iter().enumerate() {
        let y = 30 + row as i32 * line_px;
        legend_area
            .draw(&PathElement::new(
                vec![(8, y), (36, y)],
                colours[k].stroke_width(3),
            ))
            .map_err(err)?;
        legend_area
            .draw(&Text::new(
                short(&report.vehicles[k].vehicle).to_owned(),
                (42, y - line_px / 2 + 2),
                ("sans-serif", (line_px - 2).min(16)),
            ))
            .map_err(err)?;
    }
    Ok(())
}

/// A scatter of measured against predicted figures, one labelled point per vehicle.
struct Scatter {
    title: String,
    x_label: &'static str,
    y_label: &'static str,
    /// (vehicle index in the report, predicted, measured).
    points: Vec<(usize, String, f64, f64)>,
    /// Whether measured and predicted are the same quantity (the line y = x is drawn).
    same_quantity: bool,
}

fn points(
    report: &SignatureReport,
    figure: impl Fn(&VehicleSignature) -> Option<(f64, f64)>,
) -> Vec<(usize, String, f64, f64)> {
    report
        .vehicles
        .iter()
        .enumerate()
        .filter_map(|(k, v)| {
            let (x, y) = figure(v)?;
            Some((k, short(&v.vehicle).to_owned(), x, y))
        })
        .collect()
}

fn scatter_plot(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    scatter: &Scatter,
    colours: &[RGBColor],
) -> DrawResult {
    let top = |f: fn(&(usize, String, f64, f64)) -> f64| {
        scatter.points.iter().map(f).fold(1.0, f64::max) * 1.1
    };
    let (mut x_top, mut y_top) = (top(|p| p.2), top(|p| p.3));
    if scatter.same_quantity {
        x_top = x_top.max(y_top);
        y_top = x_top;
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&scatter.title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..x_top, 0.0..y_top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(scatter.x_label)
        .y_desc(scatter.y_label)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    if scatter.same_quantity {
        // Measured equal to predicted.
        chart
            .draw_series(LineSeries::new(
                [(0.0, 0.0), (x_top, y_top)],
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(err)?;
    }
    for (k, name, x, y) in &scatter.points {
        let colour = colours[*k];
        let point = EmptyElement::at((*x, *y))
            + Circle::new((0, 0), 5, colour.filled())
            + Text::new(
                name.clone(),
                (8, -14),
                ("sans-serif", 12).into_font().color(&colour),
            );
        chart.draw_series([point]).map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signature::report;

    #[test]
    fn the_plots_are_pngs_of_the_figures() {
        let profiles: Vec<_> = mvdata_schemas::catalogue()
            .iter()
            .filter(|p| {
                ["vehicle.lincoln.mkz_2017", "vehicle.carlamotors.firetruck"]
                    .contains(&p.id.as_str())
            })
            .cloned()
            .collect();
        let episodes: Vec<EpisodeSignature> = profiles
            .iter()
            .enumerate()
            .map(|(k, p)| EpisodeSignature {
                vehicle: p.id.clone(),
                seed: 1,
                route_index: 0,
                launch_accel_mps2: Some(2.0 + k as f64),
                braking_decel_mps2: Some(4.0),
                corner_speed_mps: None,
                trip_time_s: Some(30.0),
                clean: true,
                speed_mps: (0..400)
                    .map(|i| (i as f32 * 0.05).min(8.0 + k as f32))
                    .collect(),
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let paths = write_plots(dir.path(), &report(&profiles, &episodes), &episodes).unwrap();
        assert_eq!(paths.len(), 3);
        for path in &paths {
            let (size, coloured) = mvdata_tests::png_colour_pixels(path);
            assert_eq!(size, SIZE_PX, "{}", path.display());
            // Drawn: more than the white page and the grey axes (the curves, points and text
            // in colour).
            assert!(
                coloured > 200,
                "{}: {coloured} coloured pixels",
                path.display()
            );
        }
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names.len(), 3, "{names:?}");
    }
}
