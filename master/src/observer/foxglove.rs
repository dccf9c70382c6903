//! Foxglove views in MCAP results: link frames (`foxglove.FrameTransforms`), the arm's
//! bodies (`foxglove.SceneUpdate`), joint states and controller signals as typed messages.
//!
//! Joint states (`sensor_msgs/msg/JointState`) and signals (`exocosim_msgs/msg/…`, a
//! `builtin_interfaces/Time timestamp` and one `float64` per field) are ROS 2 messages in
//! CDR, written at every output row like the components' channels. The frames and the
//! scene are JSON with Foxglove's own schemas (the 3D panel knows them by name); the
//! frames are derived from recorded outputs, so they are published at `frame_period`
//! (default every 10 ms of simulation time, which a 3D view at screen rates never
//! misses) rather than at every row, and the scene, which never changes, at
//! `scene_period`.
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
//! frame_period = 0.01            # publish the frames every this many seconds (default 0.01)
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
//! Signal field names must be ROS 2 field names (lower-case letters, digits and single
//! underscores, starting with a letter).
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
use super::cdr::{self, Template};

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
fn default_frame_period() -> f64 {
    0.01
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
    /// Publish the frame transforms at most this often \[s\] (every row when the output
    /// interval is longer).
    #[serde(default = "default_frame_period")]
    pub frame_period: f64,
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
    message: Template,
}

#[derive(Debug, Clone)]
struct Signals {
    topic: String,
    /// `exocosim_msgs/msg/<Name>`.
    schema_name: String,
    definition: String,
    message: Template,
}

/// One channel a [`View`] writes.
#[derive(Debug, Clone)]
pub struct ViewChannel {
    pub topic: String,
    pub schema_name: String,
    /// `jsonschema` or `ros2msg`.
    pub schema_encoding: &'static str,
    pub schema: Vec<u8>,
    /// `json` or `cdr`.
    pub message_encoding: &'static str,
}

/// A view spec resolved against a run's [`Layout`]: every variable is a column of the row
/// `[time, layout.variables…]` the MCAP writer receives.
#[derive(Debug, Clone)]
pub struct View {
    root: String,
    scene_period: f64,
    /// `frame_period` in ns.
    frame_period_ns: u64,
    tf_topic: String,
    scene_topic: String,
    frames: Vec<Frame>,
    /// The scene's entities as JSON text, split where each entity's timestamp goes.
    scene_parts: Vec<String>,
    joint_states: Vec<JointStates>,
    signals: Vec<Signals>,
    next_scene: f64,
    /// Log time (ns) from which the frames are due again.
    next_frames_ns: u64,
    /// Reused for the JSON messages.
    json: String,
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

/// One `sensor_msgs/JointState` topic: each joint's position (required), velocity and
/// effort (optional) resolved to row columns and laid out as one CDR message. ROS leaves a
/// list empty when no joint has it; where only some joints map one, the others are NaN.
fn joint_states(js: &JointStatesSpec, layout: &Layout) -> Result<JointStates, String> {
    let what = format!("joint_states '{}'", js.topic);
    let opt = |v: &Option<String>| -> Result<Option<usize>, String> {
        v.as_deref().map(|n| column(layout, &what, n)).transpose()
    };
    let mut position = Vec::new();
    let mut velocity = Vec::new();
    let mut effort = Vec::new();
    for joint in &js.joints {
        position.push(Some(column(layout, &what, &joint.position)?));
        velocity.push(opt(&joint.velocity)?);
        effort.push(opt(&joint.effort)?);
    }
    let mut b = cdr::Builder::new();
    b.stamp().string("").length(js.joints.len());
    for joint in &js.joints {
        b.string(&joint.name);
    }
    for list in [&position, &velocity, &effort] {
        if list.iter().all(Option::is_none) {
            b.length(0);
            continue;
        }
        b.length(list.len());
        for c in list {
            b.value(c.map_or(cdr::Value::Missing, cdr::Value::Real));
        }
    }
    Ok(JointStates {
        topic: js.topic.clone(),
        message: b.finish(),
    })
}

/// One plain-signals topic as a CDR message: `builtin_interfaces/Time timestamp`, then one
/// `float64` per field in name order.
fn signals(s: &SignalsSpec, layout: &Layout) -> Result<Signals, String> {
    let what = format!("signals '{}'", s.topic);
    let mut definition = "builtin_interfaces/Time timestamp\n".to_owned();
    let mut b = cdr::Builder::new();
    b.stamp();
    for (name, var) in &s.fields {
        if !cdr::is_field_name(name) || name == "timestamp" {
            return Err(format!(
                "{what}: field '{name}' is not a ROS 2 field name (lower-case letters, digits \
                 and single underscores, starting with a letter; not 'timestamp')"
            ));
        }
        definition.push_str(&format!("float64 {name}\n"));
        b.value(cdr::Value::Real(column(layout, &what, var)?));
    }
    Ok(Signals {
        topic: s.topic.clone(),
        schema_name: String::new(),
        definition,
        message: b.finish(),
    })
}

impl View {
    /// Checks the spec against the recorded variables; errors name the frame/joint/field.
    pub fn new(spec: &ViewSpec, layout: &Layout) -> Result<View, String> {
        for (name, period) in [
            ("scene_period", spec.scene_period),
            ("frame_period", spec.frame_period),
        ] {
            if !(period > 0.0 && period.is_finite()) {
                return Err(format!("{name} {period} is not a positive number"));
            }
        }
        let (frames, scene_entities) = frames(spec, layout)?;
        let joint_states = spec
            .joint_states
            .iter()
            .map(|js| joint_states(js, layout))
            .collect::<Result<Vec<_>, _>>()?;
        let mut signals = spec
            .signals
            .iter()
            .map(|s| signals(s, layout))
            .collect::<Result<Vec<_>, _>>()?;
        let mut taken = Vec::new();
        for s in &mut signals {
            let base = cdr::message_name(&s.topic);
            s.schema_name = format!("exocosim_msgs/msg/{}", cdr::unique(base, &mut taken, ""));
        }
        Ok(View {
            root: spec.root.clone(),
            scene_period: spec.scene_period,
            frame_period_ns: ((spec.frame_period * 1e9).round() as u64).max(1),
            tf_topic: spec.tf_topic.clone(),
            scene_topic: spec.scene_topic.clone(),
            frames,
            scene_parts: scene_parts(&scene_entities),
            joint_states,
            signals,
            next_scene: f64::NEG_INFINITY,
            next_frames_ns: 0,
            json: String::new(),
        })
    }

    /// The fixed frame's name.
    pub fn root(&self) -> &str {
        &self.root
    }

    /// Every channel this view writes, in the order `View::messages` numbers them.
    pub fn channels(&self) -> Vec<ViewChannel> {
        let json = |topic: &str, name: &str, schema: Json| ViewChannel {
            topic: topic.to_owned(),
            schema_name: name.to_owned(),
            schema_encoding: "jsonschema",
            schema: schema.to_string().into_bytes(),
            message_encoding: "json",
        };
        let ros2 = |topic: &str, name: &str, text: String| ViewChannel {
            topic: topic.to_owned(),
            schema_name: name.to_owned(),
            schema_encoding: "ros2msg",
            schema: text.into_bytes(),
            message_encoding: "cdr",
        };
        let mut out = Vec::new();
        if !self.frames.is_empty() {
            out.push(json(
                &self.tf_topic,
                "foxglove.FrameTransforms",
                frame_transforms_schema(),
            ));
        }
        if !self.scene_parts.is_empty() {
            out.push(json(
                &self.scene_topic,
                "foxglove.SceneUpdate",
                scene_update_schema(),
            ));
        }
        for j in &self.joint_states {
            out.push(ros2(
                &j.topic,
                "sensor_msgs/msg/JointState",
                cdr::schema_text(
                    cdr::JOINT_STATE_DEFINITION,
                    &[
                        ("std_msgs/Header", cdr::HEADER_DEFINITION),
                        ("builtin_interfaces/Time", cdr::TIME_DEFINITION),
                    ],
                ),
            ));
        }
        for s in &self.signals {
            out.push(ros2(
                &s.topic,
                &s.schema_name,
                cdr::schema_text(
                    &s.definition,
                    &[("builtin_interfaces/Time", cdr::TIME_DEFINITION)],
                ),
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

    /// Writes this row's messages as `(channel index in [`View::channels`] order, body)`;
    /// the frames only when due (`frame_period`), the scene every `scene_period`.
    pub(crate) fn messages(&mut self, row: &[f64], mut emit: impl FnMut(usize, Body<'_>)) {
        let time = row[0];
        let ns = (time * 1e9).round().max(0.0) as u64;
        let mut ch = 0;
        let stamp = stamp_json(ns);
        if !self.frames.is_empty() {
            if ns >= self.next_frames_ns {
                self.next_frames_ns = (ns / self.frame_period_ns + 1) * self.frame_period_ns;
                let buf = &mut self.json;
                buf.clear();
                buf.push_str("{\"transforms\":[");
                for (i, f) in self.frames.iter().enumerate() {
                    let t = f
                        .parts
                        .iter()
                        .fold(Transform::IDENTITY, |t, p| t.then(&p.transform(row)));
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
                emit(ch, Body::Bytes(buf.as_bytes()));
            }
            ch += 1;
        }
        if !self.scene_parts.is_empty() {
            if time >= self.next_scene {
                self.next_scene = if self.next_scene == f64::NEG_INFINITY {
                    time + self.scene_period
                } else {
                    self.next_scene + self.scene_period
                };
                let buf = &mut self.json;
                buf.clear();
                buf.push_str(&self.scene_parts[0]);
                for part in &self.scene_parts[1..] {
                    buf.push_str(&stamp);
                    buf.push_str(part);
                }
                emit(ch, Body::Bytes(buf.as_bytes()));
            }
            ch += 1;
        }
        for j in &self.joint_states {
            emit(ch, Body::Cdr(&j.message));
            ch += 1;
        }
        for s in &self.signals {
            emit(ch, Body::Cdr(&s.message));
            ch += 1;
        }
    }
}

/// A view message's body: JSON text ready to copy, or a CDR layout to write the row with.
pub(crate) enum Body<'a> {
    Bytes(&'a [u8]),
    Cdr(&'a Template),
}

impl Body<'_> {
    /// Appends the body for `row` to `out`.
    pub(crate) fn write(&self, row: &[f64], out: &mut Vec<u8>) {
        match self {
            Body::Bytes(b) => out.extend_from_slice(b),
            Body::Cdr(t) => t.write(row, out),
        }
    }
}

/// The `foxglove.SceneUpdate` JSON of `entities` cut where each entity's timestamp goes:
/// `parts[0]`, stamp, `parts[1]`, stamp, … (empty when there are no entities).
fn scene_parts(entities: &[Json]) -> Vec<String> {
    if entities.is_empty() {
        return Vec::new();
    }
    // A marker no serialized number or name can contain, replaced by the cut.
    const MARK: &str = "\u{1}stamp\u{1}";
    let entities: Vec<Json> = entities
        .iter()
        .map(|e| {
            let mut e = e.clone();
            e["timestamp"] = Json::String(MARK.into());
            e
        })
        .collect();
    let text = json!({"deletions": [], "entities": entities}).to_string();
    let quoted = serde_json::to_string(MARK).expect("strings serialize");
    text.split(quoted.as_str()).map(str::to_owned).collect()
}

fn json_str(s: &str) -> String {
    serde_json::to_string(s).expect("strings serialize")
}

/// `{"sec":…,"nsec":…}` of a log time in ns.
fn stamp_json(ns: u64) -> String {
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
