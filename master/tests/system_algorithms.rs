//! Exact-solution tests of the stepping algorithms, with the in-crate mock models.

use exocosim::algorithm::Algorithm;
use exocosim::execution::{ExecError, Execution, ExecutionConfig};
use exocosim::observer::{MemoryObserver, Observer};
use exocosim::system::mock::{MockLoader, real_parameters, ssd_document, write_temp_ssd};
use exocosim::system::{self, System};

fn load(body: &str) -> (tempfile::TempDir, System) {
    let (dir, path) = write_temp_ssd(&ssd_document(body));
    let sys = system::load(&path, &mut MockLoader::standard()).expect("valid system");
    (dir, sys)
}

fn config(algorithm: Algorithm, h: f64, stop: f64) -> ExecutionConfig {
    ExecutionConfig {
        algorithm,
        step_size: Some(h),
        stop_time: Some(stop),
        ..ExecutionConfig::default()
    }
}

fn run(sys: System, cfg: ExecutionConfig) -> (MemoryObserver, exocosim::execution::RunSummary) {
    let mut exec = Execution::new(sys, cfg, None, Vec::new()).expect("execution");
    let mut mem = MemoryObserver::default();
    let summary = exec.run(&mut [&mut mem as &mut dyn Observer]).expect("run");
    (mem, summary)
}

const TWO_FIRST_ORDER: (f64, f64, f64, f64) = (0.8, 0.5, -1.5, 2.0); // ka, ta, kb, tb

fn two_first_order_body() -> String {
    let (ka, ta, kb, tb) = TWO_FIRST_ORDER;
    format!(
        r#"<ssd:Elements>
  <ssd:Component name="a" source="first_order.fmu">{}</ssd:Component>
  <ssd:Component name="b" source="first_order.fmu">{}</ssd:Component>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
  <ssd:Connection startElement="b" startConnector="y" endElement="a" endConnector="u"/>
</ssd:Connections>"#,
        real_parameters(&[("k", ka), ("tau", ta), ("x0", 1.0)]),
        real_parameters(&[("k", kb), ("tau", tb), ("x0", 0.0)]),
    )
}

/// The discrete solution of two first-order systems `x' = (k·u − x)/τ` coupled
/// `u_a = x_b`, `u_b = x_a`, with inputs held over each step (exact exponential step).
fn expected_two_first_order(algorithm: Algorithm, h: f64, n: usize) -> Vec<(f64, f64)> {
    let (ka, ta, kb, tb) = TWO_FIRST_ORDER;
    let (ea, eb) = ((-h / ta).exp(), (-h / tb).exp());
    let (mut xa, mut xb) = (1.0f64, 0.0f64);
    let mut out = vec![(xa, xb)];
    for _ in 0..n {
        let xa_new = ka * xb + (xa - ka * xb) * ea;
        let ub = match algorithm {
            Algorithm::Jacobi => xa,
            Algorithm::GaussSeidel => xa_new, // a steps first (declaration order), b sees it
        };
        let xb_new = kb * ub + (xb - kb * ub) * eb;
        xa = xa_new;
        xb = xb_new;
        out.push((xa, xb));
    }
    out
}

#[test]
fn coupled_first_order_matches_exact_discrete_solution_for_both_algorithms() {
    let h = 0.01;
    for algorithm in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let (_d, sys) = load(&two_first_order_body());
        let (mem, summary) = run(sys, config(algorithm, h, 2.0));
        assert_eq!(summary.macro_steps, 200);
        let expected = expected_two_first_order(algorithm, h, 200);
        let ya = mem.column("a.y").unwrap();
        let yb = mem.column("b.y").unwrap();
        assert_eq!(ya.len(), 201);
        for (i, (ea, eb)) in expected.iter().enumerate() {
            assert!(
                (ya[i] - ea).abs() < 1e-12,
                "{algorithm} a.y row {i}: {} vs {ea}",
                ya[i]
            );
            assert!(
                (yb[i] - eb).abs() < 1e-12,
                "{algorithm} b.y row {i}: {} vs {eb}",
                yb[i]
            );
            assert!((mem.times[i] - i as f64 * h).abs() < 1e-12);
        }
    }
    // The two algorithms really differ on this system.
    let gs = expected_two_first_order(Algorithm::GaussSeidel, h, 10);
    let ja = expected_two_first_order(Algorithm::Jacobi, h, 10);
    assert!((gs[10].1 - ja[10].1).abs() > 1e-4);
}

#[test]
fn output_interval_decimates_rows() {
    let (_d, sys) = load(&two_first_order_body());
    let mut cfg = config(Algorithm::GaussSeidel, 0.01, 1.0);
    cfg.output_interval = Some(0.1);
    let (mem, _) = run(sys, cfg);
    assert_eq!(mem.times.len(), 11);
    let expected = expected_two_first_order(Algorithm::GaussSeidel, 0.01, 100);
    for (row, t) in mem.times.iter().enumerate() {
        assert!((t - row as f64 * 0.1).abs() < 1e-12);
        assert!((mem.rows[row][0] - expected[row * 10].0).abs() < 1e-12);
    }
}

/// Declared backwards: g2 ← g1 ← src. Gains feed through, so Gauss–Seidel must run
/// src, g1, g2 and every gain sees its source's value of the same macro step.
fn feedthrough_chain_body() -> String {
    format!(
        r#"<ssd:Elements>
  <ssd:Component name="g2" source="gain.fmu">{}</ssd:Component>
  <ssd:Component name="g1" source="gain.fmu">{}</ssd:Component>
  <ssd:Component name="src" source="first_order.fmu">{}</ssd:Component>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="g1" startConnector="y" endElement="g2" endConnector="u"/>
  <ssd:Connection startElement="src" startConnector="y" endElement="g1" endConnector="u"/>
</ssd:Connections>"#,
        real_parameters(&[("g", 3.0)]),
        real_parameters(&[("g", -2.0)]),
        real_parameters(&[("k", 1.0), ("tau", 0.3), ("x0", 1.0)]),
    )
}

#[test]
fn gauss_seidel_orders_feedthrough_chain_by_dependencies() {
    let (_d, sys) = load(&feedthrough_chain_body());
    let exec = Execution::new(
        sys,
        config(Algorithm::GaussSeidel, 0.05, 1.0),
        None,
        Vec::new(),
    )
    .unwrap();
    let names: Vec<&str> = exec
        .order()
        .iter()
        .map(|&c| exec.system().components[c].name.as_str())
        .collect();
    assert_eq!(names, ["src", "g1", "g2"]);

    let (_d, sys) = load(&feedthrough_chain_body());
    let (mem, _) = run(sys, config(Algorithm::GaussSeidel, 0.05, 1.0));
    let src = mem.column("src.y").unwrap();
    let g2 = mem.column("g2.y").unwrap();
    for i in 0..src.len() {
        assert!((g2[i] - (-6.0) * src[i]).abs() < 1e-12, "row {i}");
    }
    // The source decays, so a lagging order would be visible.
    assert!((src[1] - src[0]).abs() > 1e-3);
}

#[test]
fn jacobi_delays_each_feedthrough_hop_by_one_step() {
    let (_d, sys) = load(&feedthrough_chain_body());
    let (mem, _) = run(sys, config(Algorithm::Jacobi, 0.05, 1.0));
    let src = mem.column("src.y").unwrap();
    let g1 = mem.column("g1.y").unwrap();
    let g2 = mem.column("g2.y").unwrap();
    for i in 2..src.len() {
        assert!((g1[i] - (-2.0) * src[i - 1]).abs() < 1e-12, "row {i}");
        assert!((g2[i] - (-6.0) * src[i - 2]).abs() < 1e-12, "row {i}");
    }
}

#[test]
fn multi_rate_components_step_every_kth_macro_step() {
    let body = format!(
        r#"<ssd:Elements>
  <ssd:Component name="fast" source="counter.fmu"/>
  <ssd:Component name="slow" source="counter.fmu">
    <ssc:Annotations><ssc:Annotation type="org.exocosim"><exocosim:Settings xmlns:exocosim="urn:exocosim" stepMultiple="3"/></ssc:Annotation></ssc:Annotations>
  </ssd:Component>
  <ssd:Component name="lag" source="first_order.fmu" stepMultiple="4">{}</ssd:Component>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="fast" startConnector="time" endElement="slow" endConnector="u"/>
</ssd:Connections>"#,
        real_parameters(&[("k", 2.0), ("tau", 0.5), ("x0", 0.0), ("u", 1.0)])
    );
    let (_d, sys) = load(&body);
    let (mem, summary) = run(sys, config(Algorithm::GaussSeidel, 0.1, 1.0));
    let steps: Vec<u64> = summary.components.iter().map(|c| c.steps).collect();
    assert_eq!(steps, [10, 4, 3]); // slow at n = 0,3,6,9; lag at n = 0,4,8
    let count = mem.column("slow.count").unwrap();
    let last_h = mem.column("slow.last_h").unwrap();
    let seen = mem.column("slow.u_seen").unwrap();
    let time = mem.column("slow.time").unwrap();
    for (row, c) in count.iter().enumerate().skip(1) {
        assert_eq!(*c, row.div_ceil(3) as f64, "row {row}");
    }
    assert!((last_h[3] - 0.3).abs() < 1e-12);
    assert!(
        (last_h[10] - 0.1).abs() < 1e-12,
        "last slow step is clipped to the stop time"
    );
    assert!((time[10] - 1.0).abs() < 1e-12);
    // Gauss–Seidel: at n = 3 (t = 0.3) `fast` has already stepped to 0.4.
    assert!((seen[4] - 0.4).abs() < 1e-12, "{}", seen[4]);
    assert!((seen[10] - 1.0).abs() < 1e-12);
    // lag: steps of 0.4, 0.4, 0.2 with u = 1, k = 2: exact exponential steps, held between.
    let y = mem.column("lag.y").unwrap();
    let x1 = 2.0 * (1.0 - (-0.4f64 / 0.5).exp());
    let x2 = 2.0 - 2.0 * (-0.8f64 / 0.5).exp();
    let x3 = 2.0 - 2.0 * (-1.0f64 / 0.5).exp();
    for (row, yr) in y.iter().enumerate().take(9).skip(1) {
        let expected = if row <= 4 { x1 } else { x2 };
        assert!((yr - expected).abs() < 1e-12, "row {row}");
    }
    assert!((y[10] - x3).abs() < 1e-12);
}

/// g1 and g2 in a loop, `g1.u = g2.y + offset`.
fn gain_loop_body(g1: f64, g2: f64, offset: f64) -> String {
    format!(
        r#"<ssd:Elements>
  <ssd:Component name="f" source="first_order.fmu"/>
  <ssd:Component name="g1" source="gain.fmu">{}</ssd:Component>
  <ssd:Component name="g2" source="gain.fmu">{}</ssd:Component>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="g1" startConnector="y" endElement="g2" endConnector="u"/>
  <ssd:Connection startElement="g2" startConnector="y" endElement="g1" endConnector="u">
    <ssc:LinearTransformation factor="1" offset="{offset:?}"/>
  </ssd:Connection>
</ssd:Connections>"#,
        real_parameters(&[("g", g1)]),
        real_parameters(&[("g", g2)]),
    )
}

#[test]
fn algebraic_loop_is_an_error_naming_the_components() {
    let (_d, sys) = load(&gain_loop_body(0.5, 0.5, 0.0));
    let err = Execution::new(
        sys,
        config(Algorithm::GaussSeidel, 0.1, 1.0),
        None,
        Vec::new(),
    )
    .err()
    .expect("algebraic loop");
    assert!(matches!(err, ExecError::AlgebraicLoop(_)));
    let msg = err.to_string();
    assert!(msg.contains("algebraic loop"), "{msg}");
    assert!(msg.contains("g1, g2"), "{msg}");
    assert!(
        !msg.contains(" f,") && !msg.contains(", f "),
        "f is not in the loop: {msg}"
    );
    assert!(msg.contains("g1.y -> g2.u"), "{msg}");
}

#[test]
fn feedback_without_feedthrough_is_not_a_loop() {
    // gain -> first order -> gain: the first order breaks the loop.
    let body = r#"<ssd:Elements>
  <ssd:Component name="g" source="gain.fmu"/>
  <ssd:Component name="f" source="first_order.fmu"/>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="g" startConnector="y" endElement="f" endConnector="u"/>
  <ssd:Connection startElement="f" startConnector="y" endElement="g" endConnector="u"/>
</ssd:Connections>"#;
    let (_d, sys) = load(body);
    assert!(exocosim::algorithm::algebraic_loops(&sys).is_empty());
    let exec = Execution::new(
        sys,
        config(Algorithm::GaussSeidel, 0.1, 1.0),
        None,
        Vec::new(),
    )
    .unwrap();
    let names: Vec<&str> = exec
        .order()
        .iter()
        .map(|&c| exec.system().components[c].name.as_str())
        .collect();
    assert_eq!(names, ["f", "g"], "g feeds through, so it follows f");
}

#[test]
fn initialization_iterates_to_the_fixed_point() {
    // f (x0 = 2) -> g1 (3) -> g2 (0.5) -> f.u, declared so that one pass is not enough.
    let body = format!(
        r#"<ssd:Elements>
  <ssd:Component name="g2" source="gain.fmu">{}</ssd:Component>
  <ssd:Component name="g1" source="gain.fmu">{}</ssd:Component>
  <ssd:Component name="f" source="first_order.fmu">{}</ssd:Component>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="f" startConnector="y" endElement="g1" endConnector="u"/>
  <ssd:Connection startElement="g1" startConnector="y" endElement="g2" endConnector="u"/>
  <ssd:Connection startElement="g2" startConnector="y" endElement="f" endConnector="u"/>
</ssd:Connections>"#,
        real_parameters(&[("g", 0.5)]),
        real_parameters(&[("g", 3.0)]),
        real_parameters(&[("x0", 2.0)]),
    );
    let (_d, sys) = load(&body);
    let mut cfg = config(Algorithm::GaussSeidel, 0.1, 1.0);
    cfg.log_inputs = true;
    let mut exec = Execution::new(sys, cfg, None, Vec::new()).unwrap();
    exec.initialize().unwrap();
    assert_eq!(exec.value("g1.y"), Some(6.0));
    assert_eq!(exec.value("g2.y"), Some(3.0));
    assert_eq!(exec.value("f.u"), Some(3.0));
}

#[test]
fn initialization_of_a_contracting_loop_converges_under_jacobi() {
    let (_d, sys) = load(&gain_loop_body(0.5, 0.5, 1.0));
    let mut exec =
        Execution::new(sys, config(Algorithm::Jacobi, 0.1, 1.0), None, Vec::new()).unwrap();
    assert!(exec.warnings.iter().any(|w| w.contains("algebraic loop")));
    exec.initialize().unwrap();
    // g2.y = 0.25 (g2.y + 1)  =>  1/3
    assert!((exec.value("g2.y").unwrap() - 1.0 / 3.0).abs() < 1e-9);
}

#[test]
fn initialization_that_diverges_names_connections_and_components() {
    let (_d, sys) = load(&gain_loop_body(2.0, 1.0, 1.0));
    let mut exec =
        Execution::new(sys, config(Algorithm::Jacobi, 0.1, 1.0), None, Vec::new()).unwrap();
    let err = exec.initialize().unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ExecError::InitNotConverged { .. }), "{msg}");
    assert!(msg.contains("after 100 iterations"), "{msg}");
    assert!(msg.contains("g1.y -> g2.u"), "{msg}");
    assert!(msg.contains("components: g1, g2"), "{msg}");
}

#[test]
fn discarded_steps_are_retried_with_halved_steps() {
    let body = format!(
        r#"<ssd:Elements>
  <ssd:Component name="d" source="discarder.fmu">{}</ssd:Component>
</ssd:Elements>"#,
        real_parameters(&[
            ("k", 1.0),
            ("tau", 0.2),
            ("x0", 0.0),
            ("u", 1.0),
            ("max_h", 0.025)
        ])
    );
    let (_d, sys) = load(&body);
    let mut cfg = config(Algorithm::GaussSeidel, 0.1, 1.0);
    cfg.step_rejection = true;
    let mut exec = Execution::new(sys, cfg, None, Vec::new()).unwrap();
    assert!(exec.step_rejection_active());
    let mut mem = MemoryObserver::default();
    let summary = exec.run(&mut [&mut mem as &mut dyn Observer]).unwrap();
    // 0.1 and 0.05 are rejected, 4 × 0.025 pass: two rejections per macro step.
    assert_eq!(summary.rejected_steps, 20);
    // Each rejected attempt ends at its first sub-step.
    assert_eq!(summary.components[0].steps, 10 * (1 + 1 + 4));
    let y = mem.column("d.y").unwrap();
    let discards = mem.column("d.discards").unwrap();
    assert_eq!(discards[10], 20.0);
    for (i, yi) in y.iter().enumerate() {
        let exact = 1.0 - (-(i as f64) * 0.1 / 0.2).exp();
        assert!((yi - exact).abs() < 1e-12, "row {i}: {yi} vs {exact}");
    }
}

#[test]
fn discard_without_step_rejection_is_an_error_naming_the_component() {
    let body = format!(
        r#"<ssd:Elements>
  <ssd:Component name="d" source="discarder.fmu">{}</ssd:Component>
  <ssd:Component name="c" source="counter.fmu"/>
</ssd:Elements>"#,
        real_parameters(&[("max_h", 0.025)])
    );
    // Not requested: the error says how to turn it on.
    let (_d, sys) = load(&body);
    let mut exec = Execution::new(
        sys,
        config(Algorithm::GaussSeidel, 0.1, 1.0),
        None,
        Vec::new(),
    )
    .unwrap();
    let err = exec.run(&mut []).unwrap_err().to_string();
    assert!(err.contains("component 'd' discarded the step"), "{err}");
    assert!(err.contains("--step-rejection"), "{err}");

    // Requested, but the counter cannot save its state, so rejection is off.
    let (_d, sys) = load(&body);
    let mut cfg = config(Algorithm::GaussSeidel, 0.1, 1.0);
    cfg.step_rejection = true;
    let mut exec = Execution::new(sys, cfg, None, Vec::new()).unwrap();
    assert!(!exec.step_rejection_active());
    assert!(
        exec.warnings
            .iter()
            .any(|w| w.contains("step rejection is off: c cannot"))
    );
    let err = exec.run(&mut []).unwrap_err().to_string();
    assert!(err.contains("component 'd' discarded the step"), "{err}");
    assert!(err.contains("canGetAndSetFMUstate"), "{err}");

    // Too few retries allowed.
    let (_d, sys) = load(&format!(
        r#"<ssd:Elements><ssd:Component name="d" source="discarder.fmu">{}</ssd:Component></ssd:Elements>"#,
        real_parameters(&[("max_h", 0.025)])
    ));
    let mut cfg = config(Algorithm::GaussSeidel, 0.1, 1.0);
    cfg.step_rejection = true;
    cfg.max_retries = 1;
    let mut exec = Execution::new(sys, cfg, None, Vec::new()).unwrap();
    let err = exec.run(&mut []).unwrap_err().to_string();
    assert!(err.contains("even with the step divided by 2"), "{err}");
}

#[test]
fn stop_time_not_a_multiple_of_the_step_clips_the_last_step() {
    let (_d, sys) =
        load(r#"<ssd:Elements><ssd:Component name="c" source="counter.fmu"/></ssd:Elements>"#);
    let (mem, summary) = run(sys, config(Algorithm::Jacobi, 0.3, 1.0));
    assert_eq!(summary.macro_steps, 4);
    assert!((mem.times[4] - 1.0).abs() < 1e-15);
    assert!((mem.column("c.last_h").unwrap()[4] - 0.1).abs() < 1e-12);
}
