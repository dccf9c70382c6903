//! Scenarios, input signals and result files (CSV/MCAP round trips, truncated MCAP); the
//! command line is tested in the `exocosim-cli` crate.

mod mcap_support;

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use exocosim::algorithm::Algorithm;
use exocosim::execution::{ExecError, Execution, ExecutionConfig};
use exocosim::observer::{CsvObserver, Layout, McapObserver, MemoryObserver, Observer};
use exocosim::scenario::{InputTable, Interpolation, Scenario};
use exocosim::system::mock::{MockLoader, real_parameters, ssd_document, write_temp_ssd};
use exocosim::system::{self, System};

fn counter_system() -> (tempfile::TempDir, System) {
    let (dir, path) = write_temp_ssd(&ssd_document(
        r#"<ssd:Elements><ssd:Component name="c" source="counter.fmu"/></ssd:Elements>"#,
    ));
    let sys = system::load(&path, &mut MockLoader::standard()).unwrap();
    (dir, sys)
}

fn cfg(h: f64, stop: f64) -> ExecutionConfig {
    ExecutionConfig {
        step_size: Some(h),
        stop_time: Some(stop),
        ..ExecutionConfig::default()
    }
}

const SCENARIO_YAML: &str = "
events:
  - time: 0.3
    variable: c.u
    action: override
    value: 5
  - time: 0.5
    variable: c.u
    action: bias
    value: 1
  - time: 0.5
    variable: c.time
    action: override
    value: -1
  - time: 0.7
    variable: c.u
    action: reset
";

#[test]
fn scenario_override_bias_and_reset_take_effect_at_the_right_step() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.yaml");
    std::fs::write(&path, SCENARIO_YAML).unwrap();
    let scenario = Scenario::load(&path).unwrap();
    let (_d, sys) = counter_system();
    let mut exec = Execution::new(sys, cfg(0.1, 1.0), Some(&scenario), Vec::new()).unwrap();
    let mut mem = MemoryObserver::default();
    exec.run(&mut [&mut mem as &mut dyn Observer]).unwrap();
    // Row r holds the input seen by the step that started at t = (r − 1)·0.1.
    let seen = mem.column("c.u_seen").unwrap();
    let expected = [0.0, 0.0, 0.0, 0.0, 5.0, 5.0, 6.0, 6.0, 0.0, 0.0, 0.0];
    assert_eq!(seen, expected);
    // The output override hides the FMU's own value from the step starting at 0.5 on.
    let time = mem.column("c.time").unwrap();
    assert!((time[5] - 0.5).abs() < 1e-12);
    assert!(time[6..].iter().all(|&t| t == -1.0), "{time:?}");
}

#[test]
fn scenario_formats_yaml_json_toml_agree() {
    let dir = tempfile::tempdir().unwrap();
    let y = dir.path().join("s.yml");
    std::fs::write(&y, SCENARIO_YAML).unwrap();
    let j = dir.path().join("s.json");
    std::fs::write(
        &j,
        r#"{"events": [
            {"time": 0.5, "variable": "c.u", "action": "bias", "value": 1},
            {"time": 0.3, "variable": "c.u", "action": "override", "value": 5},
            {"time": 0.5, "variable": "c.time", "action": "override", "value": -1},
            {"time": 0.7, "variable": "c.u", "action": "reset"}]}"#,
    )
    .unwrap();
    let t = dir.path().join("s.toml");
    std::fs::write(
        &t,
        r#"
[[events]]
time = 0.3
variable = "c.u"
action = "override"
value = 5.0
[[events]]
time = 0.5
variable = "c.u"
action = "bias"
value = 1.0
[[events]]
time = 0.5
variable = "c.time"
action = "override"
value = -1.0
[[events]]
time = 0.7
variable = "c.u"
action = "reset"
"#,
    )
    .unwrap();
    let sy = Scenario::load(&y).unwrap();
    assert_eq!(sy, Scenario::load(&t).unwrap());
    // JSON lists the events in another order; sorting by time is stable.
    let sj = Scenario::load(&j).unwrap();
    assert_eq!(sj.events.len(), 4);
    assert_eq!(sj.events[0].time, 0.3);
    let bad = dir.path().join("bad.yaml");
    std::fs::write(
        &bad,
        "events:\n  - time: 1\n    variable: c.u\n    action: override\n",
    )
    .unwrap();
    let err = Scenario::load(&bad).unwrap_err().to_string();
    assert!(
        err.contains("bad.yaml") && err.contains("needs a value"),
        "{err}"
    );
}

#[test]
fn scenario_naming_an_unknown_variable_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.yaml");
    std::fs::write(
        &path,
        "events:\n  - {time: 1, variable: c.nosuch, action: set, value: 1}\n",
    )
    .unwrap();
    let scenario = Scenario::load(&path).unwrap();
    let (_d, sys) = counter_system();
    let err = Execution::new(sys, cfg(0.1, 1.0), Some(&scenario), Vec::new())
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("component 'c' has no variable 'nosuch'"),
        "{err}"
    );
}

#[test]
fn csv_input_signals_with_linear_and_hold_interpolation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("in.csv");
    std::fs::write(&path, "time,c.u\n0,0\n0.25,2.5\n1,10\n").unwrap();
    for (interp, expected) in [
        (Interpolation::Linear, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]),
        (Interpolation::Hold, [0.0, 0.0, 0.0, 2.5, 2.5, 2.5]),
    ] {
        let (_d, sys) = counter_system();
        let table = InputTable::load(&path).unwrap();
        let mut c = cfg(0.1, 0.6);
        c.interpolation = interp;
        let mut exec = Execution::new(sys, c, None, vec![table]).unwrap();
        let mut mem = MemoryObserver::default();
        exec.run(&mut [&mut mem as &mut dyn Observer]).unwrap();
        let seen = mem.column("c.u_seen").unwrap();
        for (r, e) in expected.iter().enumerate() {
            assert!(
                (seen[r + 1] - e).abs() < 1e-12,
                "{interp:?} row {}: {} vs {e}",
                r + 1,
                seen[r + 1]
            );
        }
    }
}

#[test]
fn input_signal_on_a_connected_input_has_two_sources() {
    let (dir, path) = write_temp_ssd(&ssd_document(
        r#"<ssd:Elements><ssd:Component name="a" source="first_order.fmu"/><ssd:Component name="c" source="counter.fmu"/></ssd:Elements>
<ssd:Connections><ssd:Connection startElement="a" startConnector="y" endElement="c" endConnector="u"/></ssd:Connections>"#,
    ));
    let sys = system::load(&path, &mut MockLoader::standard()).unwrap();
    let csv = dir.path().join("in.csv");
    std::fs::write(&csv, "time,c.u\n0,1\n").unwrap();
    let err = Execution::new(
        sys,
        cfg(0.1, 1.0),
        None,
        vec![InputTable::load(&csv).unwrap()],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(err.contains("'c.u' has two sources"), "{err}");
    std::fs::write(&csv, "t,c.u\n0,1\n").unwrap();
    assert!(
        InputTable::load(&csv)
            .unwrap_err()
            .to_string()
            .contains("first column must be named 'time'")
    );
    std::fs::write(&csv, "time,c.u\n0,1\n0,2\n").unwrap();
    assert!(
        InputTable::load(&csv)
            .unwrap_err()
            .to_string()
            .contains("line 3: time 0 does not increase")
    );
}

fn two_first_order() -> (tempfile::TempDir, System) {
    let body = format!(
        r#"<ssd:Elements>
  <ssd:Component name="a" source="first_order.fmu">{}</ssd:Component>
  <ssd:Component name="b" source="first_order.fmu">{}</ssd:Component>
  <ssd:Component name="n" source="counter.fmu"/>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
  <ssd:Connection startElement="b" startConnector="y" endElement="a" endConnector="u"/>
</ssd:Connections>"#,
        real_parameters(&[("k", 0.5), ("tau", 0.3), ("x0", 1.0)]),
        real_parameters(&[("k", -1.0), ("tau", 0.7)]),
    );
    let (dir, path) = write_temp_ssd(&ssd_document(&body));
    let sys = system::load(&path, &mut MockLoader::standard()).unwrap();
    (dir, sys)
}

#[derive(serde::Deserialize)]
struct Row {
    time: f64,
    #[serde(flatten)]
    values: HashMap<String, f64>,
}

#[test]
fn csv_and_mcap_results_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let csv_path = dir.path().join("out.csv");
    let mcap_path = dir.path().join("out.mcap");
    let (_d, sys) = two_first_order();
    let mut c = cfg(0.01, 1.0);
    c.output_interval = Some(0.05);
    let mut exec = Execution::new(sys, c, None, Vec::new()).unwrap();
    let mut mem = MemoryObserver::default();
    let mut csv_obs = CsvObserver::new(&csv_path);
    let mut mcap_obs = McapObserver::new(&mcap_path);
    let summary = exec
        .run(&mut [&mut mem as &mut dyn Observer, &mut csv_obs, &mut mcap_obs])
        .unwrap();
    assert_eq!(summary.output_rows, 21);

    // CSV: `time` first, then component.variable columns; values round-trip exactly.
    let text = std::fs::read_to_string(&csv_path).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        "time,a.y,b.y,n.time,n.last_h,n.u_seen,n.count"
    );
    let mut reader = csv::Reader::from_path(&csv_path).unwrap();
    let rows: Vec<Row> = reader.deserialize().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 21);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.time, mem.times[i]);
        for (j, col) in mem.columns.iter().enumerate() {
            assert_eq!(row.values[col], mem.rows[i][j], "{col} row {i}");
        }
    }

    // MCAP: one channel per component, ros2msg + CDR, log time = sim time in ns.
    let bytes = std::fs::read(&mcap_path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    assert_eq!(summary.channels.len(), 3);
    let mut per_topic: HashMap<String, Vec<(u64, serde_json::Value)>> = HashMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "cdr");
        let schema = m.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "ros2msg");
        let text = std::str::from_utf8(&schema.data).unwrap();
        assert!(text.contains("\nfloat64 time\n"), "{text}");
        per_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, mcap_support::decode(&m)));
    }
    let mut topics: Vec<&String> = per_topic.keys().collect();
    topics.sort();
    assert_eq!(topics, ["a", "b", "n"]);
    let ya = mem.column("a.y").unwrap();
    let count = mem.column("n.count").unwrap();
    for (i, (log_time, msg)) in per_topic["a"].iter().enumerate() {
        assert_eq!(*log_time, (mem.times[i] * 1e9).round() as u64);
        // The values' own bits: exactly what was recorded.
        assert_eq!(msg["time"].as_f64().unwrap(), mem.times[i]);
        assert_eq!(msg["y"].as_f64().unwrap(), ya[i]);
    }
    let last = &per_topic["n"][20].1;
    assert_eq!(last["count"].as_i64().unwrap(), count[20] as i64);
    assert_eq!(last["count"].as_i64().unwrap(), 100);
}

fn layout_one() -> Layout {
    Layout {
        components: vec!["m".into()],
        variables: vec![exocosim::observer::LoggedVariable {
            component: 0,
            name: "x".into(),
            kind: exocosim::model_description::ValueKind::Real,
            slot: 0,
        }],
    }
}

#[test]
fn unfinished_mcap_is_readable_up_to_the_last_flush() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.mcap");
    let mut obs = McapObserver::new(&path).with_flush_interval(Duration::ZERO);
    obs.start(&layout_one()).unwrap();
    for i in 0..49 {
        obs.record(i as f64 * 0.1, &[i as f64]).unwrap();
    }
    let len49 = std::fs::metadata(&path).unwrap().len() as usize;
    obs.record(4.9, &[49.0]).unwrap();
    // No finish(): as if the process were killed. Every record flushed a complete chunk.
    let bytes = std::fs::read(&path).unwrap();
    let read = |buf: &[u8]| -> Vec<f64> {
        let opts = mcap::read::Options::IgnoreEndMagic.into();
        let mut out = Vec::new();
        for m in mcap::MessageStream::new_with_options(buf, opts).unwrap() {
            match m {
                Ok(m) => out.push(mcap_support::decode(&m)["x"].as_f64().unwrap()),
                Err(_) => break,
            }
        }
        out
    };
    let all = read(&bytes);
    assert_eq!(all.len(), 50);
    assert_eq!(all[49], 49.0);
    // Cut into the middle of the last chunk: everything before it survives.
    assert!(bytes.len() > len49);
    for cut_at in [len49 + 1, (len49 + bytes.len()) / 2, bytes.len() - 1] {
        let cut = read(&bytes[..cut_at]);
        assert!(cut.len() >= 49, "cut at {cut_at}: {} messages", cut.len());
    }
    drop(obs); // the writer's drop finishes the file; it must still be valid afterwards
    let bytes = std::fs::read(&path).unwrap();
    assert!(mcap::Summary::read(&bytes).is_ok());
}

#[test]
fn unfinished_csv_has_complete_rows_up_to_the_last_flush() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.csv");
    let mut obs = CsvObserver::new(&path).with_flush_interval(Duration::ZERO);
    obs.start(&layout_one()).unwrap();
    for i in 0..10 {
        obs.record(i as f64, &[i as f64 * 0.5]).unwrap();
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 11);
    assert_eq!(lines[0], "time,m.x");
    assert_eq!(lines[10], "9.0,4.5");
    std::mem::forget(obs); // never finished
}

#[test]
fn csv_quotes_column_names_only_when_needed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.csv");
    let mut obs = CsvObserver::new(&path);
    let mut layout = layout_one();
    layout.variables[0].name = "der(x, y)".into();
    obs.start(&layout).unwrap();
    obs.record(0.0, &[1e-300]).unwrap();
    obs.finish().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text, "time,\"m.der(x, y)\"\n0.0,1e-300\n");
}

#[test]
fn real_time_pacing_reports_lateness() {
    let (_d, sys) = counter_system();
    let mut c = cfg(0.005, 0.1);
    c.real_time = Some(2.0); // twice as fast as real time: 50 ms
    let mut exec = Execution::new(sys, c, None, Vec::new()).unwrap();
    let summary = exec.run(&mut []).unwrap();
    let rt = summary.realtime.clone().unwrap();
    assert_eq!(rt.steps, 20);
    assert!(
        summary.wall_time >= Duration::from_millis(49),
        "{:?}",
        summary.wall_time
    );
    assert!(rt.p50 <= rt.p99 && rt.p99 <= rt.max);
    let text = summary.to_string();
    assert!(text.contains("lateness p50"), "{text}");
    assert!(text.contains("real-time factor"), "{text}");
}

/// `a` (first order, input `u` free) feeds the gain `g` = 1e300: once a scenario sets
/// `a.u` = 1e300 at t = 0.05, `g.y` overflows.
fn overflowing_system() -> (tempfile::TempDir, System, std::path::PathBuf) {
    let body = format!(
        r#"<ssd:Elements>
  <ssd:Component name="a" source="first_order.fmu">{}</ssd:Component>
  <ssd:Component name="g" source="gain.fmu">{}</ssd:Component>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="a" startConnector="y" endElement="g" endConnector="u"/>
</ssd:Connections>"#,
        real_parameters(&[("k", 1.0), ("tau", 0.01), ("x0", 0.0)]),
        real_parameters(&[("g", 1e300)]),
    );
    let (dir, path) = write_temp_ssd(&ssd_document(&body));
    let sys = system::load(&path, &mut MockLoader::standard()).unwrap();
    let scen = dir.path().join("s.json");
    std::fs::write(
        &scen,
        r#"{"events": [{"time": 0.05, "variable": "a.u", "action": "set", "value": 1e300}]}"#,
    )
    .unwrap();
    (dir, sys, scen)
}

#[test]
fn a_non_finite_output_stops_the_run_naming_it_and_keeps_the_rows_before() {
    // Jacobi passes a.y to g one step later.
    for (algorithm, at) in [(Algorithm::GaussSeidel, 0.06), (Algorithm::Jacobi, 0.07)] {
        let (dir, sys, scen) = overflowing_system();
        let scenario = Scenario::load(&scen).unwrap();
        let mut c = cfg(0.01, 1.0);
        c.algorithm = algorithm;
        let mut exec = Execution::new(sys, c, Some(&scenario), Vec::new()).unwrap();
        let path = dir.path().join("r.csv");
        let mut csv = CsvObserver::new(&path);
        let err = exec.run(&mut [&mut csv]).unwrap_err();
        assert!(
            matches!(
                &err,
                ExecError::NonFinite { component, variable, time, .. }
                    if component == "g" && variable == "y" && (time - at).abs() < 1e-12
            ),
            "{algorithm}: {err}"
        );
        assert!(err.to_string().contains("'g' returned y = inf"), "{err}");
        // The rows up to the last good step are written, and the file closed.
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "time,a.y,g.y", "{algorithm}");
        let last: f64 = lines
            .last()
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!((last - (at - 0.01)).abs() < 1e-9, "{algorithm}: {text}");
        assert_eq!(
            lines.len(),
            1 + ((at - 0.01) / 0.01_f64).round() as usize + 1,
            "{text}"
        );
    }
}

#[test]
fn a_stop_flag_ends_the_run_after_the_current_step_with_the_files_closed() {
    let (dir, sys) = counter_system();
    let mut c = cfg(1e-3, 1.0);
    c.output_interval = Some(0.1);
    let mut exec = Execution::new(sys, c, None, Vec::new()).unwrap();
    // Raised (as a signal handler would) from the first progress callback, at step 256.
    let flag = Arc::new(AtomicBool::new(false));
    exec.set_stop_flag(Arc::clone(&flag));
    exec.on_progress(Box::new(move |_| flag.store(true, Ordering::Relaxed)));
    let path = dir.path().join("r.mcap");
    let mut mcap = McapObserver::new(&path);
    let err = exec.run(&mut [&mut mcap]).unwrap_err();
    assert!(
        matches!(err, ExecError::Interrupted { steps: 256, time } if (time - 0.256).abs() < 1e-12),
        "{err}"
    );
    // Rows at 0, 0.1, 0.2 and at the step the run stopped at; the MCAP is complete (it has
    // its summary section with the statistics).
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, 4, "{stats:?}");
}

#[test]
fn initialization_that_does_not_converge_names_what_still_changes() {
    // g1.u = g2.y + 1, g2.u = g1.y, both gains 2: the fixed point runs away.
    let body = format!(
        r#"<ssd:Elements>
  <ssd:Component name="g1" source="gain.fmu">{p}</ssd:Component>
  <ssd:Component name="g2" source="gain.fmu">{p}</ssd:Component>
</ssd:Elements>
<ssd:Connections>
  <ssd:Connection startElement="g1" startConnector="y" endElement="g2" endConnector="u"/>
  <ssd:Connection startElement="g2" startConnector="y" endElement="g1" endConnector="u">
    <ssc:LinearTransformation factor="1" offset="1"/>
  </ssd:Connection>
</ssd:Connections>"#,
        p = real_parameters(&[("g", 2.0)]),
    );
    let (_dir, path) = write_temp_ssd(&ssd_document(&body));
    let sys = system::load(&path, &mut MockLoader::standard()).unwrap();
    let mut c = cfg(0.01, 0.1);
    c.algorithm = Algorithm::Jacobi;
    c.init_max_iterations = 5;
    let mut exec = Execution::new(sys, c, None, Vec::new()).unwrap();
    let err = exec.initialize().unwrap_err().to_string();
    assert!(err.contains("did not converge after 5 iterations"), "{err}");
    assert!(err.contains("(components: g1, g2)"), "{err}");
    assert!(err.contains("g2.y -> g1.u"), "{err}");
    assert!(err.contains("g1.y -> g2.u"), "{err}");
}
