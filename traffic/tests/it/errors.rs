//! Errors name what is wrong; the singleton cannot be started twice; close-then-start works.

use mvdata_traffic::{Sumo, SumoConfig, Town, TrafficError};

use crate::{grid_net, sumo_lock};

#[test]
fn missing_net_file_is_named() {
    let _lock = sumo_lock();
    let err = Sumo::start(&SumoConfig::new("/no/such/town.net.xml", 1)).unwrap_err();
    assert!(matches!(err, TrafficError::NetMissing(_)));
    assert!(err.to_string().contains("/no/such/town.net.xml"), "{err}");
}

#[test]
fn broken_net_file_gives_sumos_message() {
    let _lock = sumo_lock();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.net.xml");
    std::fs::write(&path, "<net><edge id=").unwrap();
    let err = Sumo::start(&SumoConfig::new(&path, 1)).unwrap_err();
    // Refused before libsumo sees it (SUMO's parser segfaults on this one).
    assert!(matches!(err, TrafficError::NetInvalid { .. }), "{err:?}");
    assert!(err.to_string().contains("broken.net.xml"), "{err}");
    // A well-formed net that crashes SUMO is caught by the out-of-process probe of user nets.
    std::fs::write(
        &path,
        "<net><edge id=\"e\" from=\"nowhere\" to=\"x\"><lane id=\"e_0\"/></edge></net>",
    )
    .unwrap();
    let err = Town::File(path.clone()).net_file(dir.path()).unwrap_err();
    assert!(matches!(err, TrafficError::NetInvalid { .. }), "{err:?}");
    assert!(err.to_string().contains("SUMO crashed loading it"), "{err}");
    // An error SUMO reports itself arrives with SUMO's message.
    let mut config = SumoConfig::new(grid_net(), 1);
    config.extra_args = vec!["--route-files".into(), "/no/such/routes.rou.xml".into()];
    match Sumo::start(&config).unwrap_err() {
        TrafficError::Sumo { call, message } => {
            assert_eq!(call, "load");
            assert!(message.contains("/no/such/routes.rou.xml"), "{message}");
        }
        other => panic!("expected a SUMO error, got {other:?}"),
    }
    // The failed load leaves the process free for the next simulation.
    Sumo::start(&SumoConfig::new(grid_net(), 1))
        .unwrap()
        .close()
        .unwrap();
}

#[test]
fn unknown_vehicle_is_named_and_singleton_is_enforced() {
    let _lock = sumo_lock();
    let net = grid_net();
    let mut sumo = Sumo::start(&SumoConfig::new(&net, 1)).unwrap();
    let err = sumo.set_speed("no-such-car", 1.0).unwrap_err();
    assert!(
        matches!(&err, TrafficError::UnknownVehicle(id) if id == "no-such-car"),
        "{err:?}"
    );
    assert!(err.to_string().contains("no-such-car"));
    let err = sumo.remove_vehicle("ghost").unwrap_err();
    assert!(err.to_string().contains("ghost"));
    // A second simulation while one is loaded is an error, never undefined behaviour, also
    // from another thread.
    assert!(matches!(
        Sumo::start(&SumoConfig::new(&net, 1)),
        Err(TrafficError::AlreadyRunning)
    ));
    let other_thread = std::thread::Builder::new()
        .name("second-sumo".into())
        .spawn(move || Sumo::start(&SumoConfig::new(grid_net(), 2)).map(|_| ()))
        .unwrap()
        .join()
        .unwrap();
    assert!(matches!(other_thread, Err(TrafficError::AlreadyRunning)));
    sumo.step().unwrap();
    assert!((sumo.time_s().unwrap() - 0.05).abs() < 1e-9);
    sumo.close().unwrap();
    // Close, then start again (even a new network) works, and time restarts.
    for _ in 0..3 {
        let mut again = Sumo::start(&SumoConfig::new(&net, 3)).unwrap();
        again.step().unwrap();
        assert!((again.time_s().unwrap() - 0.05).abs() < 1e-9);
        drop(again);
    }
}
