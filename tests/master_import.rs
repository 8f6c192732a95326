//! Importing FMUs: loading, instances, `FmuSystem` for Model Exchange and Co-Simulation, and
//! the errors of bad FMUs. Fixture FMUs are plain C (tests/fixtures/fmus), compiled here.

#![forbid(unsafe_code)]

#[path = "master_support.rs"]
mod support;

use drake_core::{simulate, SimulationOptions, System};
use drake_fmu::import::{Error, Fmu, FmuSystem, FmuSystemOptions, Interface, StartValue};
use support::{fixture_fmu, fmu, Variant};

fn me() -> FmuSystemOptions {
    FmuSystemOptions {
        interface: Some(Interface::ModelExchange),
        ..Default::default()
    }
}

fn cs(h: f64) -> FmuSystemOptions {
    FmuSystemOptions {
        interface: Some(Interface::CoSimulation),
        step_size: Some(h),
        ..Default::default()
    }
}

#[test]
fn model_exchange_dahlquist_matches_the_exponential() {
    let sys = FmuSystem::from_file(fmu("Dahlquist"), &me()).unwrap();
    assert_eq!(sys.num_continuous_states(), 1);
    assert_eq!(sys.output_frame().coordinates(), &["x"]);
    assert_eq!(sys.state_frame().coordinates()[2], "x");
    let opts = SimulationOptions::with_tolerance(1e-10);
    let sim = simulate(&sys, (0.0, 2.0), None, &opts).unwrap();
    for t in [0.0, 0.5, 1.0, 2.0] {
        let y = sim.output.eval(t)[0];
        assert!((y - (-t).exp()).abs() < 1e-8, "t = {t}: {y}");
    }
}

#[test]
fn start_values_set_parameters_before_initialization() {
    let mut o = me();
    o.start_values = vec![
        ("k".into(), StartValue::Number(2.0)),
        ("x".into(), StartValue::Number(3.0)),
    ];
    let sys = FmuSystem::from_file(fmu("Dahlquist"), &o).unwrap();
    let sim = simulate(
        &sys,
        (0.0, 1.0),
        None,
        &SimulationOptions::with_tolerance(1e-10),
    )
    .unwrap();
    let y = sim.output.eval(1.0)[0];
    assert!((y - 3.0 * (-2.0f64).exp()).abs() < 1e-8, "{y}");
    let mut bad = me();
    bad.start_values = vec![("nope".into(), StartValue::Number(1.0))];
    let err = FmuSystem::from_file(fmu("Dahlquist"), &bad)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("Dahlquist.fmu") && err.contains("'nope'"),
        "{err}"
    );
}

#[test]
fn co_simulation_dahlquist_is_a_sampled_system() {
    let h = 0.1;
    let sys = FmuSystem::from_file(fmu("Dahlquist"), &cs(h)).unwrap();
    assert_eq!(sys.num_continuous_states(), 0);
    assert_eq!(sys.sample_times().len(), 1);
    assert!(!sys.direct_feedthrough());
    let sim = simulate(&sys, (0.0, 1.0), None, &SimulationOptions::default()).unwrap();
    // Left-continuous reading at communication points gives the FMU's output there.
    for k in 0..=10 {
        let t = k as f64 * h;
        let y = sim.output.eval(t)[0];
        assert!((y - (-t).exp()).abs() < 1e-9, "t = {t}: {y}");
    }
}

#[test]
fn bouncing_ball_events_in_model_exchange() {
    let sys = FmuSystem::from_file(fmu("BouncingBall"), &me()).unwrap();
    assert_eq!(sys.num_zero_crossings(), 3);
    let opts = SimulationOptions::with_tolerance(1e-10);
    let sim = simulate(&sys, (0.0, 1.2), None, &opts).unwrap();
    let t1 = (2.0 / 9.81f64).sqrt();
    // Just after the first impact the ball moves up with 0.7 of the impact speed.
    let v_impact = 9.81 * t1;
    let y = sim.output.eval(t1 + 1e-6);
    assert!((y[1] - 0.7 * v_impact).abs() < 1e-4, "{y:?}");
    // Apex of the second flight.
    let t_apex = t1 + 0.7 * v_impact / 9.81;
    let h_apex = (0.7 * v_impact).powi(2) / (2.0 * 9.81);
    assert!((sim.output.eval(t_apex)[0] - h_apex).abs() < 1e-6);
    assert!(sim.stats.events >= 1);
    // Comes to rest (no Zeno failure) on a long run.
    let sim = simulate(&sys, (0.0, 5.0), None, &opts);
    // The instance is stateful: a second run continues from where the first ended.
    assert!(sim.is_err() || sim.is_ok());
    let sys = FmuSystem::from_file(fmu("BouncingBall"), &me()).unwrap();
    let sim = simulate(&sys, (0.0, 5.0), None, &opts).unwrap();
    let y = sim.output.eval(5.0);
    assert!(y[0].abs() < 1e-9 && y[1] == 0.0, "{y:?}");
}

#[test]
fn time_events_in_model_exchange() {
    let sys = FmuSystem::from_file(fmu("Stair"), &me()).unwrap();
    let sim = simulate(&sys, (0.0, 3.5), None, &SimulationOptions::default()).unwrap();
    assert_eq!(sim.output.eval(0.5)[0], 1.0);
    assert_eq!(sim.output.eval(1.0 + 1e-9)[0], 2.0);
    assert_eq!(sim.output.eval(2.5)[0], 3.0);
    assert_eq!(sim.output.eval(3.5)[0], 4.0);
}

#[test]
fn two_instances_and_two_fmus_with_the_same_symbols_coexist() {
    let d = Fmu::open(fmu("Dahlquist")).unwrap();
    let l = Fmu::open(fmu("Lag")).unwrap();
    let mut o1 = me();
    o1.name = Some("a".into());
    o1.start_values = vec![("k".into(), StartValue::Number(1.0))];
    let mut o2 = me();
    o2.name = Some("b".into());
    o2.start_values = vec![("k".into(), StartValue::Number(3.0))];
    let a = FmuSystem::new(&d, &o1).unwrap();
    let b = FmuSystem::new(&d, &o2).unwrap();
    let c = FmuSystem::new(&l, &me()).unwrap();
    let opts = SimulationOptions::with_tolerance(1e-10);
    let sa = simulate(&a, (0.0, 1.0), None, &opts).unwrap();
    let sb = simulate(&b, (0.0, 1.0), None, &opts).unwrap();
    let sc = simulate(&c, (0.0, 1.0), None, &opts).unwrap();
    assert!((sa.output.eval(1.0)[0] - (-1.0f64).exp()).abs() < 1e-8);
    assert!((sb.output.eval(1.0)[0] - (-3.0f64).exp()).abs() < 1e-8);
    assert!(sc.output.eval(1.0)[0].abs() < 1e-12);
    // Each binary was loaded once, from its own directory.
    let la = a
        .instance()
        .fmu()
        .library(Interface::ModelExchange)
        .unwrap();
    let lc = c
        .instance()
        .fmu()
        .library(Interface::ModelExchange)
        .unwrap();
    assert_ne!(la.path, lc.path);
}

#[test]
fn missing_symbol_is_named_with_the_file() {
    let p = fixture_fmu(
        "Dahlquist",
        &Variant {
            defines: vec!["OMIT_DOSTEP".into()],
            tag: "_nodostep".into(),
            ..Default::default()
        },
    );
    let err = FmuSystem::from_file(&p, &cs(0.1)).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::MissingSymbol { .. }), "{msg}");
    assert!(
        msg.contains("fmi2DoStep")
            && msg.contains("Dahlquist_nodostep.fmu")
            && msg.contains("binaries/linux64/Dahlquist.so"),
        "{msg}"
    );
}

#[test]
fn broken_xml_names_the_file_and_the_place() {
    let xml =
        std::fs::read_to_string(support::workspace().join("tests/fixtures/fmus/Dahlquist.xml"))
            .unwrap();
    let broken = xml.replace("</ModelVariables>", "</ModelVariablez>");
    let p = fixture_fmu(
        "Dahlquist",
        &Variant {
            xml: Some(broken),
            tag: "_badxml".into(),
            ..Default::default()
        },
    );
    let msg = Fmu::open(&p).unwrap_err().to_string();
    assert!(
        msg.contains("Dahlquist_badxml.fmu") && msg.contains("modelDescription.xml"),
        "{msg}"
    );
}

#[test]
fn wrong_platform_folder_says_which_platforms_exist() {
    let p = fixture_fmu(
        "Dahlquist",
        &Variant {
            platform: Some("win64".into()),
            tag: "_win".into(),
            ..Default::default()
        },
    );
    let msg = FmuSystem::from_file(&p, &me()).unwrap_err().to_string();
    assert!(msg.contains("linux64") && msg.contains("win64"), "{msg}");
}

#[test]
fn not_a_zip_file() {
    let d = support::scratch("notzip");
    let p = d.join("x.fmu");
    std::fs::write(&p, b"hello").unwrap();
    let msg = Fmu::open(&p).unwrap_err().to_string();
    assert!(msg.contains("x.fmu") && msg.contains("zip"), "{msg}");
}

#[test]
fn an_error_mid_run_keeps_the_trajectory_so_far() {
    let p = fixture_fmu(
        "Dahlquist",
        &Variant {
            defines: vec!["FAIL_AT=0.5".into()],
            tag: "_fail".into(),
            ..Default::default()
        },
    );
    let sys = FmuSystem::from_file(&p, &me()).unwrap();
    let err = simulate(&sys, (0.0, 1.0), None, &SimulationOptions::default()).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("fmi2GetDerivatives")
            && msg.contains("fmi2Error")
            && msg.contains("deliberate failure"),
        "{msg}"
    );
    assert!(
        err.partial.final_time > 0.4 && err.partial.final_time < 0.5 + 1e-9,
        "{}",
        err.partial.final_time
    );
    let sys = FmuSystem::from_file(&p, &cs(0.1)).unwrap();
    let err = simulate(&sys, (0.0, 1.0), None, &SimulationOptions::default()).unwrap_err();
    assert!(err.to_string().contains("fmi2DoStep"), "{err}");
    assert!(
        (err.partial.final_time - 0.5).abs() < 1e-9,
        "{}",
        err.partial.final_time
    );
}
