//! Foxglove views in MCAP results: link frames (`foxglove.FrameTransforms`), the arm's
//! bodies (`foxglove.SceneUpdate`), joint states and controller signals as typed messages.
//!
//! Which variables carry what is not hard-wired: a small *view spec* (TOML, YAML or JSON)
//! maps recorded `component.variable`s to frames, joints and signals. Each frame is the
//! product, left to right, of an optional translation, an optional roll–pitch–yaw rotation,
//! an optional standard (`dh`) or modified (`mdh`) Denavit–Hartenberg link and an optional
//! revolute joint about a fixed axis; every number in them may instead be the name of a
//! recorded variable. So a chain's link frames come straight from its joint angles (the
//! DH rows of `crates/kinematics/chains/*.toml`, in metres and radians), and a pose that
//! an FMU computes (the Kinematics FMU's `x y z roll pitch yaw`) can be shown as it is.
//!
//! ```toml
//! root = "world"                 # the fixed frame (default "world")
//! scene_period = 1.0             # re-publish the scene every this many seconds (default 1)
//!
//! [[frames]]
//! name = "link1"
//! parent = "world"
//! mdh = { a = 0.0, alpha = 0.0, d = -0.72102, theta = "arm.q1" }
//! shape = { kind = "cylinder", size = [0.05, 0.05, 0.3], position = [0, 0, 0.15] }
//!
//! [[joint_states]]
//! topic = "/arm/joint_states"
//! joints = [{ name = "q1", position = "arm.q1", velocity = "arm.dq1", effort = "spring1.torque" }]
//!
//! [[signals]]
//! topic = "/admittance"
//! fields = { theta_dyn1 = "adm1.theta_dyn", tau_user1 = "adm1.tau_user" }
//! ```
//!
//! The message layouts follow Foxglove's published schemas (`foxglove.FrameTransforms`,
//! `foxglove.SceneUpdate`: field names, nesting, `{sec, nsec}` times); the JSON schemas
//! written into the file are generated here from those layouts.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Deserialize;
use serde_json::{Value as Json, json};

use super::Layout;

/// A number in the spec: a constant or the name of a recorded variable.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Scalar {
    Constant(f64),
    Variable(String),
}

impl Default for Scalar {
    fn default() -> Self {
        Scalar::Constant(0.0)
    }
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DhSpec {
    #[serde(default)]
    pub a: Scalar,
    #[serde(default)]
    pub alpha: Scalar,
    #[serde(default)]
    pub d: Scalar,
    #[serde(default)]
    pub theta: Scalar,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RevoluteSpec {
    pub axis: [f64; 3],
    pub angle: Scalar,
    #[serde(default)]
    pub offset: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    Cylinder,
    Cube,
    Sphere,
}

/// A body drawn in a frame (Foxglove's cylinder is along its z axis).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeSpec {
    pub kind: ShapeKind,
    /// Extent along x, y, z \[m\] (diameters for cylinders and spheres).
    pub size: [f64; 3],
    /// Centre of the body in the frame \[m\].
    #[serde(default)]
    pub position: [f64; 3],
    /// Orientation of the body in the frame, roll–pitch–yaw \[rad\].
    #[serde(default)]
    pub rpy: [f64; 3],
    /// RGBA in 0…1.
    #[serde(default = "default_color")]
    pub color: [f64; 4],
}

fn default_color() -> [f64; 4] {
    [0.55, 0.6, 0.7, 1.0]
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    pub name: String,
    #[serde(default)]
    pub parent: Option<String>,
    #[serde(default)]
    pub translation: Option<[Scalar; 3]>,
    #[serde(default)]
    pub rpy: Option<[Scalar; 3]>,
    #[serde(default)]
    pub dh: Option<DhSpec>,
    #[serde(default)]
    pub mdh: Option<DhSpec>,
    #[serde(default)]
    pub revolute: Option<RevoluteSpec>,
    #[serde(default)]
    pub shape: Option<ShapeSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    pub name: String,
    pub position: String,
    #[serde(default)]
    pub velocity: Option<String>,
    #[serde(default)]
    pub effort: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointStatesSpec {
    pub topic: String,
    pub joints: Vec<JointSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalsSpec {
    pub topic: String,
    /// Field name → `component.variable`.
    pub fields: BTreeMap<String, String>,
}

fn default_root() -> String {
    "world".into()
}
fn default_scene_period() -> f64 {
    1.0
}
fn default_tf_topic() -> String {
    "/tf".into()
}
fn default_scene_topic() -> String {
    "/scene".into()
}

/// The view spec file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewSpec {
    #[serde(default = "default_root")]
    pub root: String,
    #[serde(default = "default_scene_period")]
    pub scene_period: f64,
    #[serde(default = "default_tf_topic")]
    pub tf_topic: String,
    #[serde(default = "default_scene_topic")]
    pub scene_topic: String,
    #[serde(default)]
    pub frames: Vec<FrameSpec>,
    #[serde(default)]
    pub joint_states: Vec<JointStatesSpec>,
    #[serde(default)]
    pub signals: Vec<SignalsSpec>,
}

impl ViewSpec {
    /// Reads a spec; the format follows the extension (`.toml`, `.yaml`/`.yml`, `.json`).
    pub fn load(path: &Path) -> Result<ViewSpec, String> {
        let where_ = path.display();
        let text = std::fs::read_to_string(path).map_err(|e| format!("{where_}: {e}"))?;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let spec: ViewSpec = match ext.as_str() {
            "toml" => toml::from_str(&text).map_err(|e| format!("{where_}: {e}"))?,
            "yaml" | "yml" => serde_yaml::from_str(&text).map_err(|e| format!("{where_}: {e}"))?,
            "json" => serde_json::from_str(&text).map_err(|e| format!("{where_}: {e}"))?,
            _ => {
                return Err(format!(
                    "{where_}: unknown view spec format (use .toml, .yaml, .yml or .json)"
                ));
            }
        };
        Ok(spec)
    }
}

/// A resolved number: a constant or a column of the recorded row.
#[derive(Debug, Clone, Copy)]
enum Source {
    Constant(f64),
    Column(usize),
}

impl Source {
    fn get(self, row: &[f64]) -> f64 {
        match self {
            Source::Constant(c) => c,
            Source::Column(i) => row[i],
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum Part {
    Translation([Source; 3]),
    Rpy([Source; 3]),
    /// Standard DH: Rz(θ)·Tz(d)·Tx(a)·Rx(α).
    Dh {
        a: Source,
        alpha: Source,
        d: Source,
        theta: Source,
    },
    /// Modified DH: Rx(α)·Tx(a)·Rz(θ)·Tz(d).
    Mdh {
        a: Source,
        alpha: Source,
        d: Source,
        theta: Source,
    },
    Revolute {
        axis: [f64; 3],
        angle: Source,
        offset: f64,
    },
}

#[derive(Debug, Clone)]
struct Frame {
    name: String,
    parent: String,
    parts: Vec<Part>,
}

#[derive(Debug, Clone)]
struct JointStates {
    topic: String,
    names: Vec<String>,
    position: Vec<usize>,
    velocity: Vec<Option<usize>>,
    effort: Vec<Option<usize>>,
}

#[derive(Debug, Clone)]
struct Signals {
    topic: String,
    /// `(",\"name\":", column)`.
    fields: Vec<(String, usize)>,
}

/// A view spec resolved against a run's [`Layout`]: every variable is a column of the row
/// `[time, layout.variables…]` the MCAP writer receives.
#[derive(Debug, Clone)]
pub struct View {
    root: String,
    scene_period: f64,
    tf_topic: String,
    scene_topic: String,
    frames: Vec<Frame>,
    /// The scene's JSON without its timestamps (they are spliced in when published).
    scene_entities: Vec<Json>,
    joint_states: Vec<JointStates>,
    signals: Vec<Signals>,
    next_scene: f64,
}

/// A rigid transform: rotation as a unit quaternion `[x, y, z, w]` and a translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    pub rotation: [f64; 4],
    pub translation: [f64; 3],
}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        rotation: [0.0, 0.0, 0.0, 1.0],
        translation: [0.0, 0.0, 0.0],
    };

    pub fn translation(t: [f64; 3]) -> Transform {
        Transform {
            translation: t,
            ..Transform::IDENTITY
        }
    }

    /// Rotation by `angle` about the unit vector `axis`.
    pub fn rotation(axis: [f64; 3], angle: f64) -> Transform {
        let (s, c) = (angle / 2.0).sin_cos();
        Transform {
            rotation: [axis[0] * s, axis[1] * s, axis[2] * s, c],
            translation: [0.0; 3],
        }
    }

    /// Fixed-axis roll (x), then pitch (y), then yaw (z): R = Rz(yaw)·Ry(pitch)·Rx(roll).
    pub fn rpy(roll: f64, pitch: f64, yaw: f64) -> Transform {
        Transform::rotation([0.0, 0.0, 1.0], yaw)
            .then(&Transform::rotation([0.0, 1.0, 0.0], pitch))
            .then(&Transform::rotation([1.0, 0.0, 0.0], roll))
    }

    /// `self · other` (apply `other` in `self`'s frame).
    pub fn then(&self, other: &Transform) -> Transform {
        Transform {
            rotation: quat_mul(self.rotation, other.rotation),
            translation: add(self.translation, rotate(self.rotation, other.translation)),
        }
    }

    /// Maps a point of this frame into the parent frame.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        add(self.translation, rotate(self.rotation, p))
    }
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    // v' = v + 2w (u × v) + 2 u × (u × v), u = vector part.
    let u = [q[0], q[1], q[2]];
    let w = q[3];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v);
    let t2 = cross(u, t);
    [
        v[0] + 2.0 * (w * t[0] + t2[0]),
        v[1] + 2.0 * (w * t[1] + t2[1]),
        v[2] + 2.0 * (w * t[2] + t2[2]),
    ]
}

const X: [f64; 3] = [1.0, 0.0, 0.0];
const Z: [f64; 3] = [0.0, 0.0, 1.0];

impl Part {
    fn transform(&self, row: &[f64]) -> Transform {
        match *self {
            Part::Translation([x, y, z]) => {
                Transform::translation([x.get(row), y.get(row), z.get(row)])
            }
            Part::Rpy([r, p, y]) => Transform::rpy(r.get(row), p.get(row), y.get(row)),
            Part::Dh { a, alpha, d, theta } => Transform::rotation(Z, theta.get(row))
                .then(&Transform::translation([a.get(row), 0.0, d.get(row)]))
                .then(&Transform::rotation(X, alpha.get(row))),
            Part::Mdh { a, alpha, d, theta } => Transform::rotation(X, alpha.get(row))
                .then(&Transform::translation([a.get(row), 0.0, 0.0]))
                .then(&Transform::rotation(Z, theta.get(row)))
                .then(&Transform::translation([0.0, 0.0, d.get(row)])),
            Part::Revolute {
                axis,
                angle,
                offset,
            } => Transform::rotation(axis, angle.get(row) + offset),
        }
    }
}

/// Row column of `component.variable` (column 0 is time).
fn column(layout: &Layout, what: &str, name: &str) -> Result<usize, String> {
    layout
        .variables
        .iter()
        .position(|v| layout.column_name(v) == name)
        .map(|i| i + 1)
        .ok_or_else(|| {
            format!(
                "{what}: variable '{name}' is not recorded (outputs are; inputs need --log-inputs)"
            )
        })
}

fn source(layout: &Layout, what: &str, s: &Scalar) -> Result<Source, String> {
    match s {
        Scalar::Constant(c) if c.is_finite() => Ok(Source::Constant(*c)),
        Scalar::Constant(c) => Err(format!("{what}: {c} is not finite")),
        Scalar::Variable(v) => Ok(Source::Column(column(layout, what, v)?)),
    }
}

fn vec3_json(v: [f64; 3]) -> Json {
    json!({"x": v[0], "y": v[1], "z": v[2]})
}

fn quat_json(q: [f64; 4]) -> Json {
    json!({"x": q[0], "y": q[1], "z": q[2], "w": q[3]})
}

/// The frame tree and its scene entities, in spec order. Kept apart from [`View::new`]
/// because the tree is the one part that needs cross-frame checks (unique names, parents
/// defined before their children).
fn frames(spec: &ViewSpec, layout: &Layout) -> Result<(Vec<Frame>, Vec<Json>), String> {
    let mut frames = Vec::new();
    let mut known: Vec<&str> = vec![spec.root.as_str()];
    let mut scene_entities = Vec::new();
    for f in &spec.frames {
        let what = format!("frame '{}'", f.name);
        if known.contains(&f.name.as_str()) {
            return Err(format!("{what}: defined twice (or the same as the root)"));
        }
        let parent = f.parent.clone().unwrap_or_else(|| spec.root.clone());
        if !known.contains(&parent.as_str()) {
            return Err(format!(
                "{what}: parent '{parent}' is not the root or an earlier frame"
            ));
        }
        let parts = frame_parts(f, layout, &what)?;
        if let Some(s) = &f.shape {
            scene_entities.push(shape_entity(&f.name, s, &what)?);
        }
        frames.push(Frame {
            name: f.name.clone(),
            parent,
            parts,
        });
        known.push(&f.name);
    }
    Ok((frames, scene_entities))
}

/// A frame's transform pieces in the order they compose (translation, rpy, DH, modified
/// DH, revolute), each bound to its row columns so a row is turned into a pose without
/// name look-ups.
fn frame_parts(f: &FrameSpec, layout: &Layout, what: &str) -> Result<Vec<Part>, String> {
    let mut parts = Vec::new();
    if let Some(t) = &f.translation {
        parts.push(Part::Translation([
            source(layout, what, &t[0])?,
            source(layout, what, &t[1])?,
            source(layout, what, &t[2])?,
        ]));
    }
    if let Some(r) = &f.rpy {
        parts.push(Part::Rpy([
            source(layout, what, &r[0])?,
            source(layout, what, &r[1])?,
            source(layout, what, &r[2])?,
        ]));
    }
    for (dh, modified) in [(&f.dh, false), (&f.mdh, true)] {
        if let Some(dh) = dh {
            let (a, alpha, d, theta) = (
                source(layout, what, &dh.a)?,
                source(layout, what, &dh.alpha)?,
                source(layout, what, &dh.d)?,
                source(layout, what, &dh.theta)?,
            );
            parts.push(if modified {
                Part::Mdh { a, alpha, d, theta }
            } else {
                Part::Dh { a, alpha, d, theta }
            });
        }
    }
    if let Some(r) = &f.revolute {
        let n = (r.axis.iter().map(|a| a * a).sum::<f64>()).sqrt();
        if !(n > 0.0 && n.is_finite() && r.offset.is_finite()) {
            return Err(format!("{what}: revolute axis must be a non-zero vector"));
        }
        parts.push(Part::Revolute {
            axis: r.axis.map(|a| a / n),
            angle: source(layout, what, &r.angle)?,
            offset: r.offset,
        });
    }
    Ok(parts)
}

/// The `foxglove.SceneEntity` drawing a frame's shape. It is built once here because it
/// never changes: it is locked to its frame, so only the frame transforms move it.
fn shape_entity(frame: &str, s: &ShapeSpec, what: &str) -> Result<Json, String> {
    if s.size.iter().any(|x| !(*x > 0.0 && x.is_finite())) {
        return Err(format!("{what}: shape size must be positive"));
    }
    let pose = json!({
        "position": vec3_json(s.position),
        "orientation": quat_json(Transform::rpy(s.rpy[0], s.rpy[1], s.rpy[2]).rotation),
    });
    let color = json!({"r": s.color[0], "g": s.color[1], "b": s.color[2], "a": s.color[3]});
    let size = vec3_json(s.size);
    let mut entity = json!({
        "frame_id": frame,
        "id": frame,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": true,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": [], "triangles": [], "texts": [], "models": [],
    });
    let (key, primitive) = match s.kind {
        ShapeKind::Cylinder => (
            "cylinders",
            json!({"pose": pose, "size": size, "bottom_scale": 1.0, "top_scale": 1.0, "color": color}),
        ),
        ShapeKind::Cube => ("cubes", json!({"pose": pose, "size": size, "color": color})),
        ShapeKind::Sphere => (
            "spheres",
            json!({"pose": pose, "size": size, "color": color}),
        ),
    };
    entity[key] = json!([primitive]);
    Ok(entity)
}

/// One `sensor_msgs/JointState` topic with each joint's position (required) and velocity
/// and effort (optional) resolved to row columns.
fn joint_states(js: &JointStatesSpec, layout: &Layout) -> Result<JointStates, String> {
    let what = format!("joint_states '{}'", js.topic);
    let opt = |v: &Option<String>| -> Result<Option<usize>, String> {
        v.as_deref().map(|n| column(layout, &what, n)).transpose()
    };
    let mut j = JointStates {
        topic: js.topic.clone(),
        names: Vec::new(),
        position: Vec::new(),
        velocity: Vec::new(),
        effort: Vec::new(),
    };
    for joint in &js.joints {
        j.names.push(joint.name.clone());
        j.position.push(column(layout, &what, &joint.position)?);
        j.velocity.push(opt(&joint.velocity)?);
        j.effort.push(opt(&joint.effort)?);
    }
    Ok(j)
}

/// One plain-signals topic; each field's JSON key is serialized once here so writing a
/// row is only number formatting.
fn signals(s: &SignalsSpec, layout: &Layout) -> Result<Signals, String> {
    let what = format!("signals '{}'", s.topic);
    let mut fields = Vec::new();
    for (name, var) in &s.fields {
        let key = serde_json::to_string(name).expect("strings serialize");
        fields.push((format!(",{key}:"), column(layout, &what, var)?));
    }
    Ok(Signals {
        topic: s.topic.clone(),
        fields,
    })
}

impl View {
    /// Checks the spec against the recorded variables; errors name the frame/joint/field.
    pub fn new(spec: &ViewSpec, layout: &Layout) -> Result<View, String> {
        if !(spec.scene_period > 0.0 && spec.scene_period.is_finite()) {
            return Err(format!(
                "scene_period {} is not a positive number",
                spec.scene_period
            ));
        }
        let (frames, scene_entities) = frames(spec, layout)?;
        let joint_states = spec
            .joint_states
            .iter()
            .map(|js| joint_states(js, layout))
            .collect::<Result<Vec<_>, _>>()?;
        let signals = spec
            .signals
            .iter()
            .map(|s| signals(s, layout))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(View {
            root: spec.root.clone(),
            scene_period: spec.scene_period,
            tf_topic: spec.tf_topic.clone(),
            scene_topic: spec.scene_topic.clone(),
            frames,
            scene_entities,
            joint_states,
            signals,
            next_scene: f64::NEG_INFINITY,
        })
    }

    /// The fixed frame's name.
    pub fn root(&self) -> &str {
        &self.root
    }

    /// Every channel this view writes: `(topic, schema name, JSON schema)`.
    pub fn channels(&self) -> Vec<(String, String, Json)> {
        let mut out = Vec::new();
        if !self.frames.is_empty() {
            out.push((
                self.tf_topic.clone(),
                "foxglove.FrameTransforms".to_owned(),
                frame_transforms_schema(),
            ));
        }
        if !self.scene_entities.is_empty() {
            out.push((
                self.scene_topic.clone(),
                "foxglove.SceneUpdate".to_owned(),
                scene_update_schema(),
            ));
        }
        for j in &self.joint_states {
            out.push((
                j.topic.clone(),
                "exocosim.JointStates".to_owned(),
                joint_states_schema(),
            ));
        }
        for s in &self.signals {
            let mut props = serde_json::Map::new();
            props.insert("timestamp".into(), time_schema("Simulation time"));
            for (key, _) in &s.fields {
                let name: String =
                    serde_json::from_str(key.trim_start_matches(',').trim_end_matches(':'))
                        .expect("keys are JSON strings");
                props.insert(name, json!({"type": "number"}));
            }
            out.push((
                s.topic.clone(),
                format!("exocosim.Signals{}", s.topic.replace('/', ".")),
                json!({"title": "exocosim.Signals", "type": "object", "properties": props}),
            ));
        }
        out
    }

    /// World transform of every frame at one row (frames in spec order).
    pub fn world_transforms(&self, row: &[f64]) -> Vec<(String, Transform)> {
        let mut world: Vec<(String, Transform)> = Vec::with_capacity(self.frames.len());
        for f in &self.frames {
            let base = world
                .iter()
                .find(|(n, _)| *n == f.parent)
                .map(|(_, t)| *t)
                .unwrap_or(Transform::IDENTITY);
            world.push((f.name.clone(), base.then(&self.local(f, row))));
        }
        world
    }

    fn local(&self, f: &Frame, row: &[f64]) -> Transform {
        f.parts
            .iter()
            .fold(Transform::IDENTITY, |t, p| t.then(&p.transform(row)))
    }

    /// Writes this row's messages as `(channel index in [`View::channels`] order, JSON)`.
    pub fn messages(&mut self, row: &[f64], buf: &mut String, mut emit: impl FnMut(usize, &str)) {
        let time = row[0];
        let mut ch = 0;
        let stamp = stamp_json(time);
        if !self.frames.is_empty() {
            buf.clear();
            buf.push_str("{\"transforms\":[");
            for (i, f) in self.frames.iter().enumerate() {
                let t = self.local(f, row);
                if i > 0 {
                    buf.push(',');
                }
                let _ = write!(
                    buf,
                    "{{\"timestamp\":{stamp},\"parent_frame_id\":{},\"child_frame_id\":{},\"translation\":",
                    json_str(&f.parent),
                    json_str(&f.name)
                );
                write_vec(buf, &["x", "y", "z"], &t.translation);
                buf.push_str(",\"rotation\":");
                write_vec(buf, &["x", "y", "z", "w"], &t.rotation);
                buf.push('}');
            }
            buf.push_str("]}");
            emit(ch, buf);
            ch += 1;
        }
        if !self.scene_entities.is_empty() {
            if time >= self.next_scene {
                self.next_scene = if self.next_scene == f64::NEG_INFINITY {
                    time + self.scene_period
                } else {
                    self.next_scene + self.scene_period
                };
                let stamp: Json = serde_json::from_str(&stamp).expect("stamp is JSON");
                let entities: Vec<Json> = self
                    .scene_entities
                    .iter()
                    .map(|e| {
                        let mut e = e.clone();
                        e["timestamp"] = stamp.clone();
                        e
                    })
                    .collect();
                buf.clear();
                buf.push_str(&json!({"deletions": [], "entities": entities}).to_string());
                emit(ch, buf);
            }
            ch += 1;
        }
        for j in &self.joint_states {
            buf.clear();
            let _ = write!(buf, "{{\"timestamp\":{stamp},\"name\":[");
            for (i, n) in j.names.iter().enumerate() {
                if i > 0 {
                    buf.push(',');
                }
                buf.push_str(&json_str(n));
            }
            buf.push_str("],\"position\":");
            write_list(buf, j.position.iter().map(|&c| Some(c)), row);
            buf.push_str(",\"velocity\":");
            write_list(buf, j.velocity.iter().copied(), row);
            buf.push_str(",\"effort\":");
            write_list(buf, j.effort.iter().copied(), row);
            buf.push('}');
            emit(ch, buf);
            ch += 1;
        }
        for s in &self.signals {
            buf.clear();
            let _ = write!(buf, "{{\"timestamp\":{stamp}");
            for (key, c) in &s.fields {
                buf.push_str(key);
                super::write_json_number(buf, row[*c]);
            }
            buf.push('}');
            emit(ch, buf);
            ch += 1;
        }
    }
}

fn json_str(s: &str) -> String {
    serde_json::to_string(s).expect("strings serialize")
}

/// `{"sec":…,"nsec":…}` of a simulation time (negative times clamp to zero).
fn stamp_json(time: f64) -> String {
    let ns = (time * 1e9).round().max(0.0) as u64;
    format!(
        "{{\"sec\":{},\"nsec\":{}}}",
        ns / 1_000_000_000,
        ns % 1_000_000_000
    )
}

fn write_vec(buf: &mut String, keys: &[&str], v: &[f64]) {
    buf.push('{');
    for (i, (k, x)) in keys.iter().zip(v).enumerate() {
        if i > 0 {
            buf.push(',');
        }
        let _ = write!(buf, "\"{k}\":");
        super::write_json_number(buf, *x);
    }
    buf.push('}');
}

/// A JSON list of the row's values; `null` where a joint has no variable for it (no
/// velocity or effort mapped), which Foxglove's plots skip.
fn write_list(buf: &mut String, cols: impl Iterator<Item = Option<usize>>, row: &[f64]) {
    buf.push('[');
    for (i, c) in cols.enumerate() {
        if i > 0 {
            buf.push(',');
        }
        match c {
            Some(c) => super::write_json_number(buf, row[c]),
            None => buf.push_str("null"),
        }
    }
    buf.push(']');
}

fn time_schema(description: &str) -> Json {
    json!({
        "type": "object",
        "title": "time",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
        },
        "description": description,
    })
}

fn vector3_schema(description: &str) -> Json {
    let n = |d: &str| json!({"type": "number", "description": d});
    json!({
        "title": "foxglove.Vector3",
        "description": description,
        "type": "object",
        "properties": {"x": n("x coordinate length"), "y": n("y coordinate length"), "z": n("z coordinate length")},
    })
}

fn quaternion_schema(description: &str) -> Json {
    let n = |d: &str| json!({"type": "number", "description": d});
    json!({
        "title": "foxglove.Quaternion",
        "description": description,
        "type": "object",
        "properties": {"x": n("x value"), "y": n("y value"), "z": n("z value"), "w": n("w value")},
    })
}

fn color_schema(description: &str) -> Json {
    let n = |d: &str| json!({"type": "number", "description": d});
    json!({
        "title": "foxglove.Color",
        "description": description,
        "type": "object",
        "properties": {
            "r": n("Red value between 0 and 1"), "g": n("Green value between 0 and 1"),
            "b": n("Blue value between 0 and 1"), "a": n("Alpha value between 0 and 1"),
        },
    })
}

fn pose_schema(description: &str) -> Json {
    json!({
        "title": "foxglove.Pose",
        "description": description,
        "type": "object",
        "properties": {
            "position": vector3_schema("Point denoting position in 3D space"),
            "orientation": quaternion_schema("Quaternion denoting orientation in 3D space"),
        },
    })
}

/// `foxglove.FrameTransforms`, as Foxglove publishes it.
pub fn frame_transforms_schema() -> Json {
    json!({
        "title": "foxglove.FrameTransforms",
        "description": "An array of FrameTransform messages",
        "type": "object",
        "properties": {
            "transforms": {
                "type": "array",
                "description": "Array of transforms",
                "items": {
                    "title": "foxglove.FrameTransform",
                    "description": "A transform between two reference frames in 3D space",
                    "type": "object",
                    "properties": {
                        "timestamp": time_schema("Timestamp of transform"),
                        "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
                        "child_frame_id": {"type": "string", "description": "Name of the child frame"},
                        "translation": vector3_schema("Translation component of the transform"),
                        "rotation": quaternion_schema("Rotation component of the transform"),
                    },
                },
            },
        },
    })
}

/// `foxglove.SceneUpdate` with the primitives this writer uses (cubes, spheres, cylinders);
/// the other primitive lists are declared as arrays and written empty.
pub fn scene_update_schema() -> Json {
    let primitive = |title: &str, extra: Json| {
        let mut props = json!({
            "pose": pose_schema("Position of the center and orientation"),
            "size": vector3_schema("Size along each axis"),
            "color": color_schema("Color"),
        });
        if let (Some(p), Some(e)) = (props.as_object_mut(), extra.as_object()) {
            p.extend(e.clone());
        }
        json!({"title": title, "type": "object", "properties": props})
    };
    let array = |items: Json, d: &str| json!({"type": "array", "items": items, "description": d});
    let any_array = |d: &str| json!({"type": "array", "description": d});
    json!({
        "title": "foxglove.SceneUpdate",
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": any_array("Scene entities to delete"),
            "entities": array(json!({
                "title": "foxglove.SceneEntity",
                "description": "A visual element in a 3D scene",
                "type": "object",
                "properties": {
                    "timestamp": time_schema("Timestamp of the entity"),
                    "frame_id": {"type": "string", "description": "Frame of reference"},
                    "id": {"type": "string", "description": "Identifier for the entity"},
                    "lifetime": {
                        "type": "object", "title": "duration",
                        "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
                        "description": "Zero: visible until replaced or deleted",
                    },
                    "frame_locked": {"type": "boolean", "description": "Follow frame_id as it moves"},
                    "metadata": any_array("Key-value metadata"),
                    "arrows": any_array("Arrow primitives"),
                    "cubes": array(primitive("foxglove.CubePrimitive", json!({})), "Cube primitives"),
                    "spheres": array(primitive("foxglove.SpherePrimitive", json!({})), "Sphere primitives"),
                    "cylinders": array(primitive("foxglove.CylinderPrimitive", json!({
                        "bottom_scale": {"type": "number", "description": "0-1, ratio of the diameter of the cylinder's bottom face (min z) to the bottom of the bounding box"},
                        "top_scale": {"type": "number", "description": "0-1, ratio of the diameter of the cylinder's top face (max z) to the top of the bounding box"},
                    })), "Cylinder primitives"),
                    "lines": any_array("Line primitives"),
                    "triangles": any_array("Triangle list primitives"),
                    "texts": any_array("Text primitives"),
                    "models": any_array("Model primitives"),
                },
            }), "Scene entities to add or replace"),
        },
    })
}

/// Joint states (after ROS `sensor_msgs/JointState`): parallel lists per joint.
pub fn joint_states_schema() -> Json {
    let list =
        |d: &str| json!({"type": "array", "items": {"type": ["number", "null"]}, "description": d});
    json!({
        "title": "exocosim.JointStates",
        "description": "Joint positions [rad], velocities [rad/s] and efforts [N·m], one entry per joint",
        "type": "object",
        "properties": {
            "timestamp": time_schema("Simulation time"),
            "name": {"type": "array", "items": {"type": "string"}, "description": "Joint names"},
            "position": list("Joint angles [rad]"),
            "velocity": list("Joint speeds [rad/s] (null where not mapped)"),
            "effort": list("Joint torques [N·m] (null where not mapped)"),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn rotations_compose_like_matrices() {
        // Rz(90°) maps x to y; Rx(90°) maps y to z.
        let rz = Transform::rotation(Z, std::f64::consts::FRAC_PI_2);
        assert!(close(rz.apply(X), [0.0, 1.0, 0.0]));
        let rx = Transform::rotation(X, std::f64::consts::FRAC_PI_2);
        // (Rx·Rz)·x = Rx·y = z
        assert!(close(rx.then(&rz).apply(X), [0.0, 0.0, 1.0]));
        // rpy(0, 0, yaw) is Rz(yaw)
        let r = Transform::rpy(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(close(r.apply(X), [0.0, 1.0, 0.0]));
        // translation then rotation: the point moves in the rotated frame
        let t = Transform::translation([1.0, 0.0, 0.0]).then(&rz);
        assert!(close(t.apply(X), [1.0, 1.0, 0.0]));
    }

    #[test]
    fn planar_two_link_dh_chain_gives_the_textbook_end_point() {
        // Two links of 0.3 m and 0.2 m in the plane: x = l1 c1 + l2 c12, y = l1 s1 + l2 s12.
        let layout = Layout {
            components: vec!["arm".into()],
            variables: ["q1", "q2"]
                .iter()
                .enumerate()
                .map(|(i, n)| super::super::LoggedVariable {
                    component: 0,
                    name: (*n).into(),
                    kind: crate::model_description::ValueKind::Real,
                    slot: i,
                })
                .collect(),
        };
        let spec: ViewSpec = toml::from_str(
            r#"
            [[frames]]
            name = "l1"
            dh = { a = 0.3, theta = "arm.q1" }
            [[frames]]
            name = "l2"
            parent = "l1"
            dh = { a = 0.2, theta = "arm.q2" }
            "#,
        )
        .unwrap();
        let view = View::new(&spec, &layout).unwrap();
        let (q1, q2) = (0.4_f64, -1.1_f64);
        let w = view.world_transforms(&[0.0, q1, q2]);
        let end = w[1].1.translation;
        let expect = [
            0.3 * q1.cos() + 0.2 * (q1 + q2).cos(),
            0.3 * q1.sin() + 0.2 * (q1 + q2).sin(),
            0.0,
        ];
        assert!(close(end, expect), "{end:?} vs {expect:?}");
    }

    #[test]
    fn unknown_variables_and_parents_are_named() {
        let layout = Layout::default();
        let spec: ViewSpec = toml::from_str(
            "[[frames]]\nname = \"a\"\nrevolute = { axis = [0,0,1], angle = \"arm.q9\" }",
        )
        .unwrap();
        let e = View::new(&spec, &layout).unwrap_err();
        assert!(e.contains("frame 'a'") && e.contains("arm.q9"), "{e}");
        let spec: ViewSpec = toml::from_str("[[frames]]\nname = \"a\"\nparent = \"b\"").unwrap();
        let e = View::new(&spec, &layout).unwrap_err();
        assert!(e.contains("parent 'b'"), "{e}");
    }
}
