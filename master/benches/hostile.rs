//! Costs of the hardening (issue 12), as one bench binary (`cargo bench -p exocosim --bench
//! hostile`):
//! - parsing a modelDescription of 40 000 and 200 000 variables and an SSD of 20 000
//!   components with 20 000 connections (the line lookup used to make both quadratic);
//! - one FMI call through an out-of-process FMU host (`--isolate`) against the same call in
//!   process, for `doStep`, `get_real` of one variable and `set_real` of one variable, on
//!   the C test FMU `TypesAll` (FMI 2.0 and 3.0).
//!
//! Prints one line per figure: the median of 7 repetitions.

#[path = "../tests/import_support/mod.rs"]
mod import_support;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use exocosim::import::{Fmu, parse_model_description};
use exocosim::instance::CoSimInstance;
use exocosim::proxy::{HostCommand, ProxyInstance};

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn time<F: FnMut()>(mut f: F) -> Duration {
    median(
        (0..7)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed()
            })
            .collect(),
    )
}

fn model_description(n: usize) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"Big\" guid=\"g\">\n  <CoSimulation modelIdentifier=\"Big\"/>\n  <ModelVariables>\n",
    );
    for i in 0..n {
        s.push_str(&format!(
            "    <ScalarVariable name=\"v{i}\" valueReference=\"{i}\" causality=\"output\" variability=\"continuous\">\n      <Real/>\n    </ScalarVariable>\n"
        ));
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure><Outputs>\n");
    for i in 0..n {
        s.push_str(&format!(
            "    <Unknown index=\"{}\" dependencies=\"\"/>\n",
            i + 1
        ));
    }
    s.push_str("  </Outputs></ModelStructure>\n</fmiModelDescription>\n");
    s
}

fn ssd(n: usize) -> String {
    let mut s = format!(
        "<?xml version=\"1.0\"?>\n<ssd:SystemStructureDescription xmlns:ssd=\"{}\" xmlns:ssc=\"{}\" version=\"1.0\" name=\"big\">\n<ssd:System name=\"root\">\n<ssd:Elements>\n",
        exocosim::ssp::NS_SSD,
        exocosim::ssp::NS_SSC
    );
    for i in 0..n {
        s.push_str(&format!(
            "  <ssd:Component name=\"c{i}\" source=\"c.fmu\">\n    <ssd:Connectors><ssd:Connector name=\"u\" kind=\"input\"><ssc:Real/></ssd:Connector><ssd:Connector name=\"y\" kind=\"output\"><ssc:Real/></ssd:Connector></ssd:Connectors>\n  </ssd:Component>\n"
        ));
    }
    s.push_str("</ssd:Elements>\n<ssd:Connections>\n");
    for i in 1..n {
        s.push_str(&format!(
            "  <ssd:Connection startElement=\"c{}\" startConnector=\"y\" endElement=\"c{i}\" endConnector=\"u\"/>\n",
            i - 1
        ));
    }
    s.push_str("</ssd:Connections>\n</ssd:System>\n</ssd:SystemStructureDescription>\n");
    s
}

fn per_call(inst: &mut dyn CoSimInstance, vr: u32) -> (Duration, Duration, Duration) {
    let n = 20_000u32;
    let h = 1e-3;
    let mut t = 0.0;
    let mut v = [0.0];
    let mut step = Vec::new();
    let mut get = Vec::new();
    let mut set = Vec::new();
    for _ in 0..7 {
        let s = Instant::now();
        for _ in 0..n {
            inst.do_step(t, h).unwrap();
            t += h;
        }
        step.push(s.elapsed() / n);
        let s = Instant::now();
        for _ in 0..n {
            inst.get_real(&[vr], &mut v).unwrap();
        }
        get.push(s.elapsed() / n);
        let s = Instant::now();
        for _ in 0..n {
            inst.set_real(&[vr], &v).unwrap();
        }
        set.push(s.elapsed() / n);
    }
    (median(step), median(get), median(set))
}

/// Wall time per macro step of `systems/sea_wall.ssd` (3 FMUs, h = 1 ms, 2000 steps after
/// initialization) in process and with every FMU isolated; `None` when the packaged FMUs
/// are not built.
fn sea_wall(host: &HostCommand) -> Option<(Duration, Duration)> {
    let ssd = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../systems/sea_wall.ssd");
    let per_step = |policy: exocosim::proxy::IsolationPolicy| -> Option<Duration> {
        let system = exocosim::proxy::load_system(&ssd, policy).ok()?;
        let config = exocosim::execution::ExecutionConfig {
            step_size: Some(1e-3),
            stop_time: Some(2.0),
            profile: false,
            ..Default::default()
        };
        let mut exec =
            exocosim::execution::Execution::new(system, config, None, Vec::new()).ok()?;
        exec.initialize().ok()?;
        let t = Instant::now();
        for _ in 0..2000 {
            exec.step().ok()?;
        }
        Some(t.elapsed() / 2000)
    };
    let local = per_step(exocosim::proxy::IsolationPolicy::default())?;
    let isolated = per_step(exocosim::proxy::IsolationPolicy {
        all: true,
        host: Some(host.clone()),
        ..Default::default()
    })?;
    Some((local, isolated))
}

fn main() {
    for n in [40_000, 200_000] {
        let xml = model_description(n);
        let d = time(|| {
            let md = parse_model_description(&xml).unwrap();
            assert_eq!(md.variables.len(), n);
        });
        let raw = time(|| {
            let doc = roxmltree::Document::parse(&xml).unwrap();
            assert!(doc.root_element().has_children());
        });
        println!(
            "  roxmltree::Document::parse alone (the floor): {:.1} ms",
            raw.as_secs_f64() * 1e3
        );
        println!(
            "parse modelDescription, {n} variables ({:.1} MB): {:.1} ms",
            xml.len() as f64 / 1e6,
            d.as_secs_f64() * 1e3
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let n = 20_000;
    let path = dir.path().join("big.ssd");
    std::fs::write(&path, ssd(n)).unwrap();
    let d = time(|| {
        let spec = exocosim::ssp::load(&path).unwrap();
        assert_eq!(spec.components.len(), n);
    });
    println!(
        "read SSD, {n} components and {} connections: {:.1} ms",
        n - 1,
        d.as_secs_f64() * 1e3
    );

    let fmus = dir.path().join("fmus");
    import_support::build_all(&fmus).unwrap();
    let host = HostCommand {
        program: PathBuf::from(env!("CARGO_BIN_EXE_exocosim-fmu-host")),
        args: Vec::new(),
    };
    for version in [import_support::FMI2, import_support::FMI3] {
        let fmu =
            Arc::new(Fmu::load(&import_support::fmu_path(&fmus, version, "TypesAll")).unwrap());
        // A settable real: the first Real input.
        let vr = fmu
            .model_description()
            .variables
            .iter()
            .find(|v| {
                v.declared_type.kind() == exocosim::model_description::ValueKind::Real
                    && matches!(v.causality, exocosim::model_description::Causality::Input)
            })
            .unwrap()
            .value_reference;
        let mut local = fmu.instantiate("local", false).unwrap();
        let mut remote = ProxyInstance::spawn(
            Arc::clone(&fmu),
            "remote",
            false,
            &host,
            Some(Duration::from_secs(10)),
        )
        .unwrap();
        for inst in [&mut *local as &mut dyn CoSimInstance, &mut remote] {
            inst.enter_initialization_mode(0.0, None, None).unwrap();
            inst.exit_initialization_mode().unwrap();
        }
        let (ls, lg, lset) = per_call(&mut *local, vr);
        let (rs, rg, rset) = per_call(&mut remote, vr);
        let ns = |d: Duration| d.as_nanos();
        println!(
            "{version} TypesAll per call, in process / isolated: doStep {} / {} ns, get_real(1) {} / {} ns, set_real(1) {} / {} ns",
            ns(ls),
            ns(rs),
            ns(lg),
            ns(rg),
            ns(lset),
            ns(rset)
        );
    }
    match sea_wall(&host) {
        Some((local, isolated)) => println!(
            "systems/sea_wall.ssd (3 FMUs) per macro step, in process / all isolated: {:.1} / {:.1} µs",
            local.as_secs_f64() * 1e6,
            isolated.as_secs_f64() * 1e6
        ),
        None => println!("systems/sea_wall.ssd skipped: build the FMUs with `cargo xtask fmus`"),
    }
}
