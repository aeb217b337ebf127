//! `mvcollect evaluate --signature`: the physics signature report on real episodes, with the
//! bounds physics puts on it, and its PNG plots (`--plot`).

use std::process::Command;

use serde_json::Value;

#[test]
fn the_signature_report_measures_each_vehicle_within_its_physics() {
    let dir = tempfile::tempdir().unwrap();
    let ids = [
        "vehicle.lincoln.mkz_2017",
        "vehicle.carlamotors.firetruck",
        "vehicle.micro.microlino",
    ];
    let profiles: Vec<_> = mvdata_schemas::catalogue()
        .iter()
        .filter(|p| ids.contains(&p.id.as_str()))
        .cloned()
        .collect();
    let file = dir.path().join("three.toml");
    std::fs::write(&file, mvdata_schemas::catalogue::to_toml(&profiles)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mvcollect"))
        .args(["evaluate", "--signature", "--json", "--routes", "2"])
        .args([
            "--route-length-m",
            "300",
            "--traffic",
            "60",
            "--vehicle-set",
        ])
        .arg(&file)
        .arg("--town-cache")
        .arg(dir.path())
        .arg("--plot")
        .arg(dir.path().join("plots"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The plots: three PNGs, drawn (the curves and points in colour).
    for name in mvdata_collector::signature_plot::PLOT_FILES {
        let path = dir.path().join("plots").join(name);
        let ((width, _), coloured) = mvdata_tests::png_colour_pixels(&path);
        assert!(
            width >= 1000 && coloured > 500,
            "{name}: {width} px wide, {coloured} coloured pixels"
        );
    }
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let vehicles = report["vehicles"].as_array().unwrap();
    assert_eq!(vehicles.len(), 3);
    let get = |id: &str| vehicles.iter().find(|v| v["vehicle"] == id).unwrap();
    for v in vehicles {
        assert_eq!(v["episodes"], 2, "{v}");
        let capability = &v["capability"];
        // Nothing decelerates harder than its brakes allow (plus drag and rolling resistance,
        // well under 1 m/s² at town speeds), nor launches harder than its drivetrain.
        let braking = v["braking_decel_mps2"]
            .as_f64()
            .expect("every vehicle braked");
        assert!(braking > 0.0, "{v}");
        assert!(
            braking <= capability["brake_mps2"].as_f64().unwrap() + 1.0,
            "{v}"
        );
        let launch = v["launch_accel_mps2"]
            .as_f64()
            .expect("every vehicle launched");
        assert!(
            launch > 0.0 && launch <= capability["launch_mps2"].as_f64().unwrap(),
            "{v}"
        );
        // The fixed controller launches at its throttle cap, so each vehicle launches as the
        // dynamics model does from rest at that throttle.
        let at_cap = capability["launch_at_cap_mps2"].as_f64().unwrap();
        assert!((launch - at_cap).abs() < 0.15 * at_cap, "{v}");
        assert!(v["corner_speed_mps"].as_f64().unwrap() > 1.0, "{v}");
    }
    // The firetruck's brakes (about 1.1 m/s²) show in its braking.
    let fire = get("vehicle.carlamotors.firetruck");
    let mkz = get("vehicle.lincoln.mkz_2017");
    assert!(
        fire["braking_decel_mps2"].as_f64().unwrap() < mkz["braking_decel_mps2"].as_f64().unwrap(),
        "{fire} {mkz}"
    );
    // Launch and brake capacities differ between the three: those correlations are computed.
    for key in ["rho_launch", "rho_braking"] {
        let rho = report[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key}: {report}"));
        assert!((-1.0..=1.0).contains(&rho), "{key} {rho}");
    }
    // The three share the tyre friction (3.5 for every catalogue car) but not their centre of
    // mass height and track: lateral load transfer gives each its own lateral limit, below the
    // bare tyre limit (0.9 g), so the cornering correlation is computed.
    let lateral: Vec<f64> = vehicles
        .iter()
        .map(|v| v["capability"]["lateral_mps2"].as_f64().unwrap())
        .collect();
    assert!(
        lateral.iter().all(|l| *l < 0.9 * 9.81 && *l > 5.0),
        "{lateral:?}"
    );
    assert!(
        lateral.iter().any(|l| (l - lateral[0]).abs() > 0.005),
        "{lateral:?}"
    );
    let rho = report["rho_cornering"]
        .as_f64()
        .expect("a cornering correlation");
    assert!((-1.0..=1.0).contains(&rho), "{rho}");
}
