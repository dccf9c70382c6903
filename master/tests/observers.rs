//! Result writers: compressed MCAP that survives truncation, `recover`, result files that
//! never destroy earlier results, the Foxglove view.

use std::path::{Path, PathBuf};
use std::time::Duration;

mod mcap_support;

use exocosim::model_description::ValueKind;
use exocosim::observer::{
    CsvObserver, Layout, LoggedVariable, McapCompression, McapObserver, Observer, Overwrite,
    ResultFiles, ViewSpec, partial_path, recover,
};

/// Two components, three variables: `arm.q1`, `arm.q2`, `ctl.on`.
fn layout() -> Layout {
    let var = |component, name: &str, kind, slot| LoggedVariable {
        component,
        name: name.into(),
        kind,
        slot,
    };
    Layout {
        components: vec!["arm".into(), "ctl".into()],
        variables: vec![
            var(0, "q1", ValueKind::Real, 0),
            var(0, "q2", ValueKind::Real, 1),
            var(1, "on", ValueKind::Boolean, 2),
        ],
    }
}

fn row(i: usize) -> (f64, [f64; 3]) {
    let t = i as f64 * 1e-3;
    (t, [(7.0 * t).sin(), (3.0 * t).cos(), (i % 2) as f64])
}

/// Writes `n` rows.
fn write_mcap(path: &Path, n: usize, obs: McapObserver) {
    let mut obs = obs;
    obs.start(&layout()).unwrap();
    for i in 0..n {
        let (t, v) = row(i);
        obs.record(t, &v).unwrap();
    }
    obs.finish().unwrap();
    assert!(path.exists());
}

/// Every message through the indexed (summary-driven) reader, as (topic, log time, decoded
/// message).
fn indexed_messages(bytes: &[u8]) -> Vec<(String, u64, serde_json::Value)> {
    let summary = mcap::Summary::read(bytes)
        .expect("summary readable")
        .expect("file has a summary");
    let mut out = Vec::new();
    for index in &summary.chunk_indexes {
        for m in summary.stream_chunk(bytes, index).unwrap() {
            let m = m.unwrap();
            out.push((
                m.channel.topic.clone(),
                m.log_time,
                mcap_support::decode(&m),
            ));
        }
    }
    out
}

#[test]
fn mcap_chunks_are_lz4_or_zstd_compressed_and_much_smaller_than_uncompressed() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("raw.mcap");
    let n = 60_000;
    write_mcap(
        &raw,
        n,
        McapObserver::new(&raw).with_compression(McapCompression::None),
    );
    let rb = std::fs::read(&raw).unwrap();
    let b = indexed_messages(&rb);
    // The default (lz4) and zstd; at most these fractions of the uncompressed file.
    for (compression, name, at_most) in [
        (None, "lz4", 0.6),
        (Some(McapCompression::Zstd), "zstd", 0.5),
    ] {
        let z = dir.path().join(format!("{name}.mcap"));
        let obs = McapObserver::new(&z);
        write_mcap(
            &z,
            n,
            compression.map_or(obs, |c| McapObserver::new(&z).with_compression(c)),
        );
        let zb = std::fs::read(&z).unwrap();
        let summary = mcap::Summary::read(&zb).unwrap().unwrap();
        assert!(summary.chunk_indexes.len() > 1, "several chunks");
        for c in &summary.chunk_indexes {
            assert_eq!(c.compression, name);
            assert!(
                c.uncompressed_size <= exocosim::observer::CHUNK_SIZE as u64 + 4096,
                "chunks are closed by size: {}",
                c.uncompressed_size
            );
        }
        assert!(
            (zb.len() as f64) < at_most * rb.len() as f64,
            "{name} {} B vs raw {} B",
            zb.len(),
            rb.len()
        );
        // Same content either way, every row on both channels.
        let a = indexed_messages(&zb);
        assert_eq!(a.len(), 2 * n);
        assert_eq!(a, b);
        let arm: Vec<_> = a.iter().filter(|m| m.0 == "arm").collect();
        let (t, v) = row(1234);
        assert_eq!(arm[1234].1, (t * 1e9).round() as u64);
        assert_eq!(arm[1234].2["q1"].as_f64().unwrap(), v[0]);
        let ctl: Vec<_> = a.iter().filter(|m| m.0 == "ctl").collect();
        assert_eq!(ctl[1233].2["on"], serde_json::Value::Bool(true));
        assert_eq!(ctl[1233].2["time"].as_f64().unwrap(), row(1233).0);
    }
}

/// Reads `bytes` start to end with every CRC check of the `mcap` crate's linear reader on
/// (chunks, data section, summary section) and parses each record; the records by opcode.
fn validated_records(bytes: &[u8]) -> std::collections::BTreeMap<u8, usize> {
    use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let options = LinearReaderOptions::default()
        .with_validate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true)
        .with_emit_chunks(true);
    let mut reader = LinearReader::new_with_options(options);
    let mut rest = bytes;
    let mut counts = std::collections::BTreeMap::new();
    while let Some(event) = reader.next_event() {
        match event.expect("a valid MCAP record") {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { opcode, data } => {
                mcap::parse_record(opcode, data).expect("a parsable record");
                *counts.entry(opcode).or_insert(0) += 1;
            }
        }
    }
    counts
}

#[test]
fn every_crc_and_index_of_the_written_file_checks_out() {
    let dir = tempfile::tempdir().unwrap();
    for compression in [
        McapCompression::Zstd,
        McapCompression::Lz4,
        McapCompression::None,
    ] {
        let path = dir.path().join(format!("{compression:?}.mcap"));
        let n = 30_000;
        write_mcap(
            &path,
            n,
            McapObserver::new(&path).with_compression(compression),
        );
        let bytes = std::fs::read(&path).unwrap();
        let records = validated_records(&bytes);
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let chunks = summary.chunk_indexes.len();
        assert!(chunks > 1, "{compression:?}: {chunks} chunks");
        // Chunks (0x06), one message index per channel per chunk (0x07), one chunk index
        // each (0x08); schemas and channels in the data section and again in the summary.
        assert_eq!(records[&0x06], chunks);
        assert_eq!(records[&0x07], 2 * chunks);
        assert_eq!(records[&0x08], chunks);
        assert_eq!((records[&0x03], records[&0x04]), (4, 4));
        let stats = summary.stats.as_ref().unwrap();
        assert_eq!(stats.message_count, 2 * n as u64);
        assert_eq!(stats.chunk_count as usize, chunks);
        assert_eq!(stats.message_end_time, (row(n - 1).0 * 1e9).round() as u64);
        // The message indexes point at the messages of their chunk, in order.
        for index in &summary.chunk_indexes {
            let indexes = summary.read_message_indexes(&bytes, index).unwrap();
            let streamed: Vec<_> = summary
                .stream_chunk(&bytes, index)
                .unwrap()
                .map(Result::unwrap)
                .collect();
            let listed: usize = indexes.values().map(Vec::len).sum();
            assert_eq!(listed, streamed.len());
            for (channel, entries) in &indexes {
                // First, middle and last (each look-up decompresses the chunk again).
                let picks = [0, entries.len() / 2, entries.len() - 1];
                for e in picks.iter().map(|&i| &entries[i]) {
                    let m = summary.seek_message(&bytes, index, e).unwrap();
                    assert_eq!(m.channel.id, channel.id);
                    assert_eq!(m.log_time, e.log_time);
                }
            }
        }
        assert_eq!(indexed_messages(&bytes).len(), 2 * n);
    }
}

#[test]
fn component_channels_are_ros2_messages_named_after_the_variables() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("names.mcap");
    let var = |component, name: &str, kind, slot| LoggedVariable {
        component,
        name: name.into(),
        kind,
        slot,
    };
    // Names that are not ROS 2 field names, one clash, an integer; a nested component.
    let layout = Layout {
        components: vec!["joint1.motor".into()],
        variables: vec![
            var(0, "J11", ValueKind::Real, 0),
            var(0, "j11", ValueKind::Real, 1),
            var(0, "der(x)", ValueKind::Real, 2),
            var(0, "ticks", ValueKind::Integer, 3),
            var(0, "on", ValueKind::Boolean, 4),
        ],
    };
    let mut obs = McapObserver::new(&path);
    obs.start(&layout).unwrap();
    let values = [0.25, -1e-300, f64::MAX, -7.0, 1.0];
    obs.record(0.5, &values).unwrap();
    obs.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let ch = summary.channels.values().next().unwrap();
    assert_eq!(ch.topic, "joint1.motor");
    assert_eq!(ch.message_encoding, "cdr");
    let schema = ch.schema.as_ref().unwrap();
    assert_eq!(schema.name, "exocosim_msgs/msg/Joint1Motor");
    assert_eq!(schema.encoding, "ros2msg");
    let names: Vec<String> = serde_json::from_str(&ch.metadata["variables"]).unwrap();
    assert_eq!(names, ["J11", "j11", "der(x)", "ticks", "on"]);
    let msgs = indexed_messages(&bytes);
    let m = &msgs[0].2;
    let fields: Vec<&String> = m.as_object().unwrap().keys().collect();
    assert_eq!(fields.len(), 6);
    assert_eq!(m["time"].as_f64().unwrap(), 0.5);
    assert_eq!(m["j11"].as_f64().unwrap(), 0.25);
    assert_eq!(m["j11_2"].as_f64().unwrap(), -1e-300);
    assert_eq!(m["der_x"].as_f64().unwrap(), f64::MAX);
    assert_eq!(m["ticks"].as_i64().unwrap(), -7);
    assert_eq!(m["on"], serde_json::Value::Bool(true));
}

/// Messages a streaming reader gets from a possibly truncated file.
fn streamed_count(bytes: &[u8]) -> usize {
    let opts = mcap::read::Options::IgnoreEndMagic.into();
    let mut n = 0;
    let Ok(stream) = mcap::MessageStream::new_with_options(bytes, opts) else {
        return 0;
    };
    for m in stream {
        if m.is_err() {
            break;
        }
        n += 1;
    }
    n
}

#[test]
fn a_truncated_mcap_loses_at_most_its_last_chunk_and_recover_makes_it_whole() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    // Several size-closed chunks (1 MiB uncompressed each).
    let n = 40_000;
    let mut obs = McapObserver::new(&path).with_flush_interval(Duration::from_secs(3600));
    obs.start(&layout()).unwrap();
    for i in 0..n {
        let (t, v) = row(i);
        obs.record(t, &v).unwrap();
    }
    obs.finish().unwrap();
    let whole = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&whole).unwrap().unwrap();
    assert!(
        summary.chunk_indexes.len() >= 3,
        "{} chunks",
        summary.chunk_indexes.len()
    );
    let total = 2 * n;
    assert_eq!(indexed_messages(&whole).len(), total);
    // Cut the file at many points; a chunk wholly before the cut must survive recovery.
    let step = (whole.len() / 97).max(1);
    for cut in (8..whole.len()).step_by(step).chain([whole.len() - 1]) {
        let cut_path = dir.path().join("cut.mcap");
        std::fs::write(&cut_path, &whole[..cut]).unwrap();
        let report = recover(&cut_path, &cut_path).unwrap();
        let fixed = std::fs::read(&cut_path).unwrap();
        let msgs = indexed_messages(&fixed);
        assert_eq!(msgs.len() as u64, report.messages, "cut at {cut}");
        let complete: u64 = summary
            .chunk_indexes
            .iter()
            .filter(|c| c.chunk_start_offset + c.chunk_length <= cut as u64)
            .map(|c| summary.stream_chunk(&whole, c).unwrap().count() as u64)
            .sum();
        assert!(
            report.messages >= complete,
            "cut at {cut}: recovered {} < {} in complete chunks",
            report.messages,
            complete
        );
        assert!(report.messages as usize <= total);
        // Recovered messages are exactly the first ones written.
        let arm: Vec<_> = msgs.iter().filter(|m| m.0 == "arm").collect();
        for (i, m) in arm.iter().enumerate() {
            assert_eq!(m.2["q1"].as_f64().unwrap(), row(i).1[0], "cut at {cut}");
        }
    }
    // A whole file recovers to the same messages.
    let copy = dir.path().join("copy.mcap");
    let report = recover(&path, &copy).unwrap();
    assert_eq!(report.messages as usize, total);
    assert!(report.stopped.is_none(), "{report}");
    assert_eq!(report.channels, 2);
    assert_eq!(report.schemas, 2);
    // Not an MCAP file at all: a clear error, the file untouched.
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"hello").unwrap();
    let e = recover(&junk, &junk).unwrap_err().to_string();
    assert!(e.contains("junk.mcap") && e.contains("not an MCAP"), "{e}");
    assert_eq!(std::fs::read(&junk).unwrap(), b"hello");
}

#[test]
fn a_zero_flush_interval_leaves_every_recorded_row_readable_without_finish() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("live.mcap");
    let mut obs = McapObserver::new(&path).with_flush_interval(Duration::ZERO);
    obs.start(&layout()).unwrap();
    for i in 0..20 {
        let (t, v) = row(i);
        obs.record(t, &v).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(streamed_count(&bytes), 2 * (i + 1));
    }
    std::mem::forget(obs); // as if killed: no finish, no drop
}

fn write_csv(path: &Path, rows: usize) {
    let mut obs = CsvObserver::new(path);
    obs.start(&layout()).unwrap();
    for i in 0..rows {
        let (t, v) = row(i);
        obs.record(t, &v).unwrap();
    }
    obs.finish().unwrap();
}

fn run_into(files: &mut ResultFiles, rows: usize) {
    for o in files.observers() {
        o.start(&layout()).unwrap();
        for i in 0..rows {
            let (t, v) = row(i);
            o.record(t, &v).unwrap();
        }
    }
}

#[test]
fn result_files_replace_targets_only_on_success_and_keep_partials_on_failure() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let mcap_path = dir.path().join("out.mcap");
    write_csv(&csv, 3);
    let earlier = std::fs::read(&csv).unwrap();
    let outputs = vec![csv.clone(), mcap_path.clone()];

    // A failed run: the earlier CSV is untouched, the partial results are closed properly.
    let mut files = ResultFiles::prepare(&outputs, &[], Overwrite::Replace, None).unwrap();
    run_into(&mut files, 100);
    let kept = files.abandon();
    assert_eq!(std::fs::read(&csv).unwrap(), earlier);
    assert!(!mcap_path.exists());
    assert_eq!(kept.len(), 2);
    assert_eq!(kept[0].partial, dir.path().join("out.partial.csv"));
    assert_eq!(kept[1].partial, dir.path().join("out.partial.mcap"));
    let partial_csv = std::fs::read_to_string(&kept[0].partial).unwrap();
    assert_eq!(partial_csv.lines().count(), 101);
    let partial_mcap = std::fs::read(&kept[1].partial).unwrap();
    assert_eq!(
        indexed_messages(&partial_mcap).len(),
        200,
        "summary written"
    );

    // A run dropped without a verdict (early return) counts as failed too.
    {
        let mut files = ResultFiles::prepare(&outputs, &[], Overwrite::Replace, None).unwrap();
        run_into(&mut files, 7);
    }
    assert_eq!(std::fs::read(&csv).unwrap(), earlier);
    assert_eq!(
        std::fs::read_to_string(dir.path().join("out.partial.csv"))
            .unwrap()
            .lines()
            .count(),
        8
    );

    // A run that fails before recording anything leaves no partial files.
    let files = ResultFiles::prepare(&outputs, &[], Overwrite::Replace, None).unwrap();
    assert!(files.abandon().is_empty());
    assert!(!partial_path(&csv).exists());

    // A successful run replaces the target and leaves no partial file.
    let mut files = ResultFiles::prepare(&outputs, &[], Overwrite::Replace, None).unwrap();
    run_into(&mut files, 50);
    let done = files.commit().unwrap();
    assert_eq!(done, outputs);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 51);
    assert_eq!(
        indexed_messages(&std::fs::read(&mcap_path).unwrap()).len(),
        100
    );
    assert!(!partial_path(&csv).exists() && !partial_path(&mcap_path).exists());

    // --no-overwrite: existing targets are refused before anything is written.
    let e = ResultFiles::prepare(&outputs, &[], Overwrite::Refuse, None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("out.csv") && e.contains("exists"), "{e}");
    assert!(!partial_path(&csv).exists());
}

#[test]
fn result_files_refuse_inputs_duplicates_and_unwritable_places_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("signals.csv");
    std::fs::write(&input, "time,a.u\n0,1\n").unwrap();
    let prepare = |outs: &[PathBuf], ins: &[&Path]| {
        ResultFiles::prepare(outs, ins, Overwrite::Replace, None)
            .err()
            .map(|e| e.to_string())
    };
    // The input itself, by another spelling, and through a hard link.
    let e = prepare(std::slice::from_ref(&input), &[&input]).unwrap();
    assert!(e.contains("input of this run"), "{e}");
    let other_spelling = dir.path().join(".").join("signals.csv");
    assert!(prepare(&[other_spelling], &[&input]).is_some());
    let link = dir.path().join("link.csv");
    std::fs::hard_link(&input, &link).unwrap();
    let e = prepare(&[link], &[&input]).unwrap();
    assert!(e.contains("input of this run"), "{e}");
    // An output whose partial file would be an input.
    let e = prepare(&[dir.path().join("signals.csv.csv")], &[]);
    assert!(e.is_none());
    std::fs::remove_file(dir.path().join("signals.csv.partial.csv")).ok();
    let trap = dir.path().join("x.partial.csv");
    std::fs::write(&trap, "time\n0\n").unwrap();
    let e = prepare(&[dir.path().join("x.csv")], &[&trap]).unwrap();
    assert!(e.contains("partial"), "{e}");
    // The same output twice.
    let a = dir.path().join("a.csv");
    let e = prepare(&[a.clone(), dir.path().join("./a.csv")], &[]).unwrap();
    assert!(e.contains("same file"), "{e}");
    // Missing directory, a directory as output, unknown format: nothing is created.
    let e = prepare(&[dir.path().join("no/such/dir/a.csv")], &[]).unwrap();
    assert!(e.contains("not usable"), "{e}");
    let e = prepare(&[dir.path().to_owned()], &[]).unwrap();
    assert!(e.contains("format") || e.contains("directory"), "{e}");
    let e = prepare(&[dir.path().join("a.txt")], &[]).unwrap();
    assert!(e.contains("unknown result format"), "{e}");
    // An unwritable second output: the first output is not even created.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.path().join("ro");
        std::fs::create_dir(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        let probe = ro.join("probe");
        let root = std::fs::write(&probe, "x").is_ok(); // root ignores permissions
        if !root {
            let first = dir.path().join("first.csv");
            std::fs::write(&first, "keep me").unwrap();
            let e = prepare(&[first.clone(), ro.join("b.mcap")], &[]).unwrap();
            assert!(e.contains("cannot write"), "{e}");
            assert_eq!(std::fs::read_to_string(&first).unwrap(), "keep me");
            assert!(!partial_path(&first).exists());
        }
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
}

const SPEC_FRAMES: &str = r#"
[[frames]]
name = "link1"
revolute = { axis = [0, 0, 1], angle = "arm.q1" }
"#;

#[test]
fn the_foxglove_view_writes_frames_scene_joint_states_and_signals() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("view.mcap");
    let spec: ViewSpec = toml::from_str(
        r#"
        scene_period = 0.01
        [[frames]]
        name = "link1"
        revolute = { axis = [0, 0, 1], angle = "arm.q1" }
        shape = { kind = "cylinder", size = [0.05, 0.05, 0.3], position = [0.15, 0, 0], rpy = [0, 1.5707963267948966, 0] }
        [[frames]]
        name = "link2"
        parent = "link1"
        translation = [0.3, 0, 0]
        revolute = { axis = [0, 0, 1], angle = "arm.q2" }
        [[joint_states]]
        topic = "/arm/joint_states"
        joints = [{ name = "j1", position = "arm.q1" }, { name = "j2", position = "arm.q2" }]
        [[signals]]
        topic = "/ctl"
        fields = { enabled = "ctl.on", q1 = "arm.q1" }
        "#,
    )
    .unwrap();
    write_mcap(&path, 100, McapObserver::new(&path).with_view(spec.clone()));
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let schema_of = |topic: &str| {
        let ch = summary
            .channels
            .values()
            .find(|c| c.topic == topic)
            .unwrap_or_else(|| panic!("channel {topic}"));
        let s = ch.schema.as_ref().unwrap();
        (
            s.name.clone(),
            s.encoding.clone(),
            ch.message_encoding.clone(),
        )
    };
    assert_eq!(
        schema_of("/tf"),
        (
            "foxglove.FrameTransforms".into(),
            "jsonschema".into(),
            "json".into()
        )
    );
    assert_eq!(schema_of("/scene").0, "foxglove.SceneUpdate");
    assert_eq!(
        schema_of("/arm/joint_states"),
        (
            "sensor_msgs/msg/JointState".into(),
            "ros2msg".into(),
            "cdr".into()
        )
    );
    assert_eq!(
        schema_of("/ctl"),
        (
            "exocosim_msgs/msg/Ctl".into(),
            "ros2msg".into(),
            "cdr".into()
        )
    );
    let msgs = indexed_messages(&bytes);
    let on = |topic: &str| -> Vec<&serde_json::Value> {
        msgs.iter().filter(|m| m.0 == topic).map(|m| &m.2).collect()
    };
    // Frames every 10 ms (the default frame_period) of the 1 ms rows.
    let tf = on("/tf");
    assert_eq!(tf.len(), 10);
    let (t, v) = row(40);
    let m = tf[4];
    assert_eq!(m["transforms"][0]["parent_frame_id"], "world");
    assert_eq!(m["transforms"][1]["parent_frame_id"], "link1");
    assert_eq!(m["transforms"][1]["child_frame_id"], "link2");
    let ns = (t * 1e9).round() as u64;
    assert_eq!(m["transforms"][0]["timestamp"]["nsec"], ns % 1_000_000_000);
    let rot = &m["transforms"][0]["rotation"];
    assert!((rot["z"].as_f64().unwrap() - (v[0] / 2.0).sin()).abs() < 1e-15);
    assert!((rot["w"].as_f64().unwrap() - (v[0] / 2.0).cos()).abs() < 1e-15);
    assert_eq!(m["transforms"][1]["translation"]["x"], 0.3);
    // Scene: at t = 0 and then every 10 ms of simulation time.
    let scene = on("/scene");
    assert_eq!(scene.len(), 10);
    let entity = &scene[0]["entities"][0];
    assert_eq!(entity["frame_id"], "link1");
    assert_eq!(entity["frame_locked"], true);
    assert_eq!(entity["cylinders"][0]["size"]["z"], 0.3);
    // Each scene carries its own log time as the entities' timestamp.
    for (_, log_time, m) in msgs.iter().filter(|m| m.0 == "/scene") {
        let stamp = &m["entities"][0]["timestamp"];
        let ns = stamp["sec"].as_u64().unwrap() * 1_000_000_000 + stamp["nsec"].as_u64().unwrap();
        assert_eq!(ns, *log_time);
    }
    // Joint states and signals, at every row.
    let js = on("/arm/joint_states");
    assert_eq!(js.len(), 100);
    let (t, v) = row(42);
    assert_eq!(js[42]["name"], serde_json::json!(["j1", "j2"]));
    assert_eq!(js[42]["position"][1].as_f64().unwrap(), v[1]);
    assert_eq!(
        js[42]["velocity"],
        serde_json::json!([]),
        "none mapped: empty"
    );
    let ns = (t * 1e9).round() as u64;
    assert_eq!(js[42]["header"]["stamp"]["nanosec"], ns % 1_000_000_000);
    let sig = on("/ctl");
    assert_eq!(sig[42]["q1"].as_f64().unwrap(), v[0]);
    assert_eq!(sig[42]["enabled"].as_f64().unwrap(), v[2]);
    assert_eq!(sig[42]["timestamp"]["nanosec"], ns % 1_000_000_000);

    // A slower frame_period; a field name ROS 2 does not allow is refused, naming it.
    let slow: ViewSpec = toml::from_str(&format!("frame_period = 0.025\n{}", SPEC_FRAMES)).unwrap();
    let p = dir.path().join("slow.mcap");
    write_mcap(&p, 100, McapObserver::new(&p).with_view(slow));
    let n = indexed_messages(&std::fs::read(&p).unwrap())
        .iter()
        .filter(|m| m.0 == "/tf")
        .count();
    assert_eq!(n, 4, "at 0, 25, 50 and 75 ms");
    let bad: ViewSpec =
        toml::from_str("[[signals]]\ntopic = \"/s\"\nfields = { Q1 = \"arm.q1\" }").unwrap();
    let mut obs = McapObserver::new(&dir.path().join("bad.mcap")).with_view(bad);
    let e = obs.start(&layout()).unwrap_err().to_string();
    assert!(e.contains("'Q1'") && e.contains("ROS 2 field name"), "{e}");

    // A view naming a variable that is not recorded fails at start, naming it.
    let bad: ViewSpec = toml::from_str(
        "[[frames]]\nname = \"x\"\nrevolute = { axis = [0,0,1], angle = \"arm.q7\" }",
    )
    .unwrap();
    let mut obs = McapObserver::new(&dir.path().join("bad.mcap")).with_view(bad);
    let e = obs.start(&layout()).unwrap_err().to_string();
    assert!(e.contains("arm.q7") && e.contains("frame 'x'"), "{e}");
}

#[test]
fn csv_cells_read_back_bit_for_bit_at_every_length_and_repeat() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("extremes.csv");
    let extremes = [
        -2.2250738585072014e-308, // the longest cell, 24 bytes
        f64::MIN_POSITIVE,
        5e-324,
        -f64::MAX,
        1e-7,
        -0.0,
        1.5e300,
        0.1 + 0.2,
    ];
    let var = |slot: usize, kind| LoggedVariable {
        component: 0,
        name: format!("v{slot}"),
        kind,
        slot,
    };
    let layout = Layout {
        components: vec!["c".into()],
        variables: vec![
            var(0, ValueKind::Real),
            var(1, ValueKind::Real),
            var(2, ValueKind::Integer),
        ],
    };
    let mut obs = CsvObserver::new(&path);
    obs.start(&layout).unwrap();
    let mut expect = Vec::new();
    // Each extreme twice in a row (the second is the cached text) and after another value.
    for (i, &x) in extremes.iter().chain(&extremes).enumerate() {
        for _ in 0..2 {
            let values = [x, extremes[(i + 3) % extremes.len()], i64::MIN as f64];
            obs.record(i as f64, &values).unwrap();
            expect.push(values);
        }
    }
    obs.record(99.0, &[f64::NAN, f64::NEG_INFINITY, 7.0])
        .unwrap();
    obs.finish().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "time,c.v0,c.v1,c.v2");
    for (line, values) in lines[1..].iter().zip(&expect) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), 4, "{line}");
        for (cell, v) in cells[1..3].iter().zip(values) {
            assert_eq!(
                cell.parse::<f64>().unwrap().to_bits(),
                v.to_bits(),
                "{line}"
            );
        }
        assert_eq!(cells[3], "-9223372036854775808");
    }
    assert_eq!(*lines.last().unwrap(), "99.0,nan,-inf,7");
    assert_eq!(lines.len(), 1 + expect.len() + 1);
}

/// Many columns (more than the writer formats ahead at once, and not a multiple of it),
/// each changing on its own period, so changed and cached cells mix in every pattern;
/// every cell is the formatter's text (shortest round trip) at every length from 1 to 24.
#[test]
fn csv_rows_of_many_columns_changing_at_their_own_periods_are_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("periods.csv");
    const COLUMNS: usize = 21;
    let kind = |j: usize| {
        if j % 3 == 2 {
            ValueKind::Integer
        } else {
            ValueKind::Real
        }
    };
    let layout = Layout {
        components: vec!["c".into()],
        variables: (0..COLUMNS)
            .map(|j| LoggedVariable {
                component: 0,
                name: format!("v{j}"),
                kind: kind(j),
                slot: j,
            })
            .collect(),
    };
    // Column j changes every (j % 4) + 1 rows; values of all magnitudes and signs.
    let value = |j: usize, i: usize| {
        let k = (i / (j % 4 + 1)) as f64 + j as f64 * 0.37;
        match kind(j) {
            ValueKind::Integer => (10f64.powi((k as i32 * 7) % 19) * (k.sin() * 9.0).round())
                .clamp(-9e18, 9e18)
                .trunc(),
            _ => (k * 1.7).sin() * 10f64.powi(((k * 13.0) as i32 % 600) - 300),
        }
    };
    let rows = 400;
    let mut obs = CsvObserver::new(&path);
    obs.start(&layout).unwrap();
    for i in 0..rows {
        let values: Vec<f64> = (0..COLUMNS).map(|j| value(j, i)).collect();
        obs.record(i as f64 * 1e-3, &values).unwrap();
    }
    obs.finish().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + rows);
    let mut lengths = std::collections::BTreeSet::new();
    for (i, line) in lines[1..].iter().enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), 1 + COLUMNS, "{line}");
        assert_eq!(cells[0], zmij::Buffer::new().format(i as f64 * 1e-3));
        for (j, cell) in cells[1..].iter().enumerate() {
            let v = value(j, i);
            let expect = match kind(j) {
                ValueKind::Integer => (v as i64).to_string(),
                _ => zmij::Buffer::new().format(v).to_owned(),
            };
            assert_eq!(*cell, expect, "row {i} column {j}: {line}");
            if kind(j) == ValueKind::Real {
                assert_eq!(
                    cell.parse::<f64>().unwrap().to_bits(),
                    v.to_bits(),
                    "{cell}"
                );
            }
            lengths.insert(cell.len());
        }
    }
    assert_eq!(
        lengths.iter().copied().collect::<Vec<_>>(),
        (1..=24).collect::<Vec<_>>(),
        "cell lengths covered"
    );
}
