//! The chain model: links, base, muscles, contacts and gravity, validated once.
//!
//! Bodies are numbered as in the paper: body 0 is the base ("link 0"), bodies `1..=n` are
//! the links from the base outward. Joint `k` (`k = 1..=n`) joins body `k - 1` and body `k`
//! at the point `J_k`; `J_1` is the world origin.
//!
//! Frames: the world frame has X horizontal, Y up and `k̂ = X̂ × Ŷ` out of the plane. The
//! frame of link `i` has its origin at `J_i`, its x axis `û_i = (cos θ_i, sin θ_i)` toward
//! `J_{i+1}` and its y axis `ŵ_i = k̂ × û_i`. The base frame is the world frame (origin `J_1`).
//! Points on a link (centre of mass, muscle attachments, contact points) are given in that
//! link's frame; points on the base in the world frame.
//!
//! A [`ChainSpec`] is the plain description (what users write, and what JSON holds); a
//! [`Chain`] is a validated, immutable spec with every reference resolved to a body index.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Muscles whose attachment points are closer than this (m) have no defined line of action.
pub const COINCIDENT_TOLERANCE: f64 = 1e-12;

/// Standard gravity along −Y, m/s².
pub const DEFAULT_GRAVITY: [f64; 2] = [0.0, -9.81];

/// A point given in polar form in a link frame: distance `r` from the frame origin and
/// angle `angle` (radians, counter-clockwise from the frame's x axis). This is the paper's
/// `(l_Ci, ε_Ci)` description of a centre of mass, or `(l_Ri, ε_Ri)` of a contact point.
pub fn polar(r: f64, angle: f64) -> [f64; 2] {
    [r * angle.cos(), r * angle.sin()]
}

/// Names as a message lists them: all of them up to 12, else the first 10 and how many there
/// are (a chain of 100,000 links does not make a megabyte-long message).
pub fn name_list(names: &[&str]) -> String {
    if names.len() <= 12 {
        return format!("{names:?}");
    }
    let head: Vec<String> = names[..10].iter().map(|n| format!("{n:?}")).collect();
    format!("[{}, … ({} in all)]", head.join(", "), names.len())
}

/// A reference to a body: by name, or by index (0 is the base, `1..=n` the links).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize)]
#[serde(untagged)]
pub enum BodyRef {
    /// Body index: 0 is the base, `i` is link `i`.
    Index(usize),
    /// Body name (a link's or the base's).
    Name(String),
}

impl From<usize> for BodyRef {
    fn from(i: usize) -> Self {
        BodyRef::Index(i)
    }
}
impl From<&str> for BodyRef {
    fn from(s: &str) -> Self {
        BodyRef::Name(s.to_owned())
    }
}
impl From<String> for BodyRef {
    fn from(s: String) -> Self {
        BodyRef::Name(s)
    }
}

/// One rigid link of the chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Unique among the bodies.
    pub name: String,
    /// `l_i = |J_i J_{i+1}|`, m (≥ 0). The length of the last link enters no output.
    pub length: f64,
    /// `m_i`, kg (> 0).
    pub mass: f64,
    /// Centre of mass `C_i` in the link frame, m: `J_i C_i = com[0] û_i + com[1] ŵ_i`.
    #[serde(deserialize_with = "point")]
    pub com: [f64; 2],
    /// `I_Ci`, moment of inertia about the centre of mass, kg·m² (≥ 0).
    pub inertia: f64,
    /// The name of the link's proximal joint `J_i` ("knee" for the shank); `None`: the
    /// link's name stands for it. Unique among the joints, and no other link's name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint: Option<String>,
}

impl Link {
    /// A link from its parameters.
    pub fn new(name: impl Into<String>, length: f64, mass: f64, com: [f64; 2], inertia: f64) -> Self {
        Link { name: name.into(), length, mass, com, inertia, joint: None }
    }
    /// The same link with its proximal joint named.
    pub fn with_joint(mut self, joint: impl Into<String>) -> Self {
        self.joint = Some(joint.into());
        self
    }
}

/// The base ("link 0"): fixed, or translating with a given acceleration of `J_1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Base {
    /// Unique among the bodies.
    pub name: String,
    /// `m_0`, kg (≥ 0). Enters only the proximal formulation.
    #[serde(default)]
    pub mass: f64,
    /// Centre of mass in the world frame, m. The base does not rotate, so its centre of mass
    /// enters no output; it is kept so that a model file describes the body completely.
    #[serde(default, deserialize_with = "point")]
    pub com: [f64; 2],
}

impl Base {
    /// A base from its parameters.
    pub fn new(name: impl Into<String>, mass: f64, com: [f64; 2]) -> Self {
        Base { name: name.into(), mass, com }
    }
}

impl Default for Base {
    fn default() -> Self {
        Base { name: "base".to_owned(), mass: 0.0, com: [0.0, 0.0] }
    }
}

/// Where a muscle is attached: a body and a point in that body's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Attachment {
    /// The body.
    pub link: BodyRef,
    /// The point, in the body's frame (world frame for the base), m.
    #[serde(deserialize_with = "point")]
    pub point: [f64; 2],
}

impl<B: Into<BodyRef>> From<(B, [f64; 2])> for Attachment {
    fn from((link, point): (B, [f64; 2])) -> Self {
        Attachment { link: link.into(), point }
    }
}

/// A muscle: a straight line of action between two attachments on different bodies. With
/// tension `T ≥ 0`, the force on each attached body has magnitude `T` and points toward the
/// other attachment. It spans every joint between its two bodies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Muscle {
    /// Unique among the muscles.
    pub name: String,
    /// One attachment (either end; the order does not matter).
    pub origin: Attachment,
    /// The other attachment.
    pub insertion: Attachment,
    /// Maximum isometric force F_max, N (> 0), if known: the scale of the muscle's activation
    /// in static optimisation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_force: Option<f64>,
}

impl Muscle {
    /// A muscle from its two attachments.
    pub fn new(name: impl Into<String>, origin: impl Into<Attachment>, insertion: impl Into<Attachment>) -> Self {
        Muscle { name: name.into(), origin: origin.into(), insertion: insertion.into(), max_force: None }
    }
    /// With a maximum isometric force, N.
    pub fn with_max_force(mut self, max_force: f64) -> Self {
        self.max_force = Some(max_force);
        self
    }
}

/// A named contact on a body: per sample it carries a world-frame force, optionally its own
/// application point and a free moment (pure couple).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Unique among the contacts.
    pub name: String,
    /// The body it acts on (0 or the base's name for the base).
    pub link: BodyRef,
    /// Default application point in the body's frame (world frame for the base), m.
    #[serde(default, deserialize_with = "point")]
    pub point: [f64; 2],
}

impl Contact {
    /// A contact from its body and default application point.
    pub fn new(name: impl Into<String>, link: impl Into<BodyRef>, point: [f64; 2]) -> Self {
        Contact { name: name.into(), link: link.into(), point }
    }
}

/// A point `[x, y]` in a model file, or a message saying what was found instead.
fn point<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<[f64; 2], D::Error> {
    struct Point;
    impl<'de> serde::de::Visitor<'de> for Point {
        type Value = [f64; 2];
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a point [x, y] of 2 numbers")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<[f64; 2], A::Error> {
            let mut values = [0.0; 2];
            let mut count = 0usize;
            while count < 2 {
                match seq.next_element::<f64>()? {
                    Some(v) => values[count] = v,
                    None => break,
                }
                count += 1;
            }
            // The rest is only counted (the whole array must be read for the message).
            while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                count += 1;
            }
            if count == 2 {
                return Ok(values);
            }
            Err(serde::de::Error::custom(format!(
                "expected a point [x, y] of 2 numbers, found {count} number{}",
                if count == 1 { "" } else { "s" }
            )))
        }
    }
    d.deserialize_seq(Point)
}

struct BodyVisitor;

impl serde::de::Visitor<'_> for BodyVisitor {
    type Value = BodyRef;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a body name (a string) or a body index (a whole number >= 0, 0 the base)")
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<BodyRef, E> {
        usize::try_from(v).map(BodyRef::Index).map_err(|_| E::custom(format!("body index {v} is too large")))
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<BodyRef, E> {
        match u64::try_from(v) {
            Ok(u) => self.visit_u64(u),
            Err(_) => Err(E::custom(format!("expected a body name or a body index >= 0 (0 the base), found {v}"))),
        }
    }
    fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<BodyRef, E> {
        Ok(BodyRef::Name(v.to_owned()))
    }
}

impl<'de> Deserialize<'de> for BodyRef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(BodyVisitor)
    }
}

fn default_gravity() -> [f64; 2] {
    DEFAULT_GRAVITY
}

/// The plain description of a chain, as written by users and stored in JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    expecting = "a chain description (an object with \"links\", and optionally \"base\", \"muscles\", \"contacts\", \"gravity\")"
)]
pub struct ChainSpec {
    /// Links 1..=n, from the base outward.
    pub links: Vec<Link>,
    /// The base (link 0).
    #[serde(default)]
    pub base: Base,
    /// Muscles, in the order their tensions are given.
    #[serde(default)]
    pub muscles: Vec<Muscle>,
    /// Contacts, in the order their loads are given.
    #[serde(default)]
    pub contacts: Vec<Contact>,
    /// World-frame gravity, m/s².
    #[serde(default = "default_gravity", deserialize_with = "point")]
    pub gravity: [f64; 2],
    /// Free-form labels the algorithms ignore, kept with the model (a preset records which
    /// one it is and the subject it was built for, so that a saved model still knows which
    /// coordinate columns of a motion file belong to it).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub metadata: BTreeMap<String, String>,
}

impl Default for ChainSpec {
    fn default() -> Self {
        ChainSpec {
            links: Vec::new(),
            base: Base::default(),
            muscles: Vec::new(),
            contacts: Vec::new(),
            gravity: DEFAULT_GRAVITY,
            metadata: BTreeMap::new(),
        }
    }
}

/// A muscle with both ends resolved, ordered proximal → distal.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedMuscle {
    /// Body index of the proximal end (the smaller index).
    pub proximal: usize,
    /// Attachment point on the proximal body, in its frame.
    pub proximal_point: [f64; 2],
    /// Body index of the distal end (the larger index).
    pub distal: usize,
    /// Attachment point on the distal body, in its frame.
    pub distal_point: [f64; 2],
}

impl ResolvedMuscle {
    /// The joints it spans, `proximal + 1 ..= distal` (joint `k` joins bodies `k-1`, `k`).
    pub fn spanned_joints(&self) -> std::ops::RangeInclusive<usize> {
        self.proximal + 1..=self.distal
    }
    /// Whether it spans joint `k` (1-based).
    pub fn spans(&self, k: usize) -> bool {
        self.proximal < k && k <= self.distal
    }
}

/// A validated, immutable chain. Build it with [`Chain::new`]; serialise it with serde
/// (it is written and read as its [`ChainSpec`], and validated again when read).
///
/// Per-body arrays are indexed by body: index 0 is the base, `1..=n` the links.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ChainSpec", into = "ChainSpec")]
pub struct Chain {
    spec: ChainSpec,
    n: usize,
    length: Vec<f64>,
    mass: Vec<f64>,
    com: Vec<[f64; 2]>,
    inertia: Vec<f64>,
    muscles: Vec<ResolvedMuscle>,
    contact_body: Vec<usize>,
    contact_point: Vec<[f64; 2]>,
}

impl TryFrom<ChainSpec> for Chain {
    type Error = Error;
    fn try_from(spec: ChainSpec) -> Result<Self> {
        Chain::new(spec)
    }
}

impl From<Chain> for ChainSpec {
    fn from(c: Chain) -> Self {
        c.spec
    }
}

fn check_finite(argument: impl FnOnce() -> String, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite { argument: argument(), found: v })
    }
}

fn check_nonnegative(argument: impl Fn() -> String, v: f64) -> Result<()> {
    check_finite(&argument, v)?;
    if v < 0.0 {
        return Err(Error::Negative { argument: argument(), found: v });
    }
    Ok(())
}

fn check_point(argument: impl Fn() -> String, p: [f64; 2]) -> Result<()> {
    for (c, v) in p.iter().enumerate() {
        check_finite(|| format!("{}[{c}]", argument()), *v)?;
    }
    Ok(())
}

fn check_unique<'a>(kind: &'static str, names: impl Iterator<Item = &'a str>) -> Result<()> {
    let mut seen: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    for (i, name) in names.enumerate() {
        if let Some(&first) = seen.get(name) {
            return Err(Error::DuplicateName { kind, name: name.to_owned(), first, second: i });
        }
        seen.insert(name, i);
    }
    Ok(())
}

impl Chain {
    /// Validate a description and build the chain.
    ///
    /// Rejected (as [`Error`] variants of kind [`crate::ErrorKind::Model`]): no links,
    /// non-finite numbers, link masses ≤ 0, negative lengths, inertias or base mass,
    /// unknown body names or indices, a muscle with both ends on one body, duplicate names.
    ///
    /// # Example
    ///
    /// ```
    /// use jointload::{Chain, ChainSpec, Link, Muscle};
    /// let chain = Chain::new(ChainSpec {
    ///     links: vec![
    ///         Link::new("upper_arm", 0.30, 2.0, [0.13, 0.0], 0.015),
    ///         Link::new("forearm", 0.27, 1.5, [0.12, 0.0], 0.010),
    ///     ],
    ///     muscles: vec![Muscle::new("biceps", ("base", [0.0, 0.02]), ("forearm", [0.04, 0.01]))],
    ///     ..Default::default()
    /// })
    /// .unwrap();
    /// assert_eq!(chain.n_links(), 2);
    /// assert_eq!(chain.spanned_joints(0), Some(1..=2));
    /// ```
    pub fn new(spec: ChainSpec) -> Result<Chain> {
        if spec.links.is_empty() {
            return Err(Error::NoLinks);
        }
        let n = spec.links.len();
        // Bodies: base first, then the links.
        check_unique(
            "bodies",
            std::iter::once(spec.base.name.as_str()).chain(spec.links.iter().map(|l| l.name.as_str())),
        )?;
        check_unique("muscles", spec.muscles.iter().map(|m| m.name.as_str()))?;
        // Joint names: unique, and none the name of another link (which would mean another
        // joint); a joint may share its own link's name.
        check_unique("joints", spec.links.iter().map(|l| l.joint.as_deref().unwrap_or(&l.name)))?;
        for (k, l) in spec.links.iter().enumerate() {
            if let Some(j) = &l.joint {
                if let Some(other) = spec.links.iter().position(|o| o.name == *j).filter(|&o| o != k) {
                    // Positions: the link with that name, then the link whose joint has it.
                    return Err(Error::DuplicateName {
                        kind: "joints and links",
                        name: j.clone(),
                        first: other,
                        second: k,
                    });
                }
                if *j == spec.base.name {
                    // The base's name means the base wherever a body is asked for.
                    return Err(Error::DuplicateName {
                        kind: "joints and bodies",
                        name: j.clone(),
                        first: 0,
                        second: k + 1,
                    });
                }
            }
        }
        check_unique("contacts", spec.contacts.iter().map(|c| c.name.as_str()))?;

        check_nonnegative(|| "base.mass".to_owned(), spec.base.mass)?;
        check_point(|| "base.com".to_owned(), spec.base.com)?;
        check_point(|| "gravity".to_owned(), spec.gravity)?;

        let mut length = vec![0.0; n + 1];
        let mut mass = vec![0.0; n + 1];
        let mut com = vec![[0.0; 2]; n + 1];
        let mut inertia = vec![0.0; n + 1];
        mass[0] = spec.base.mass;
        com[0] = spec.base.com;
        for (i, l) in spec.links.iter().enumerate() {
            check_nonnegative(|| format!("links[{i}].length"), l.length)?;
            check_finite(|| format!("links[{i}].mass"), l.mass)?;
            if l.mass <= 0.0 {
                return Err(Error::NonPositiveMass { argument: format!("links[{i}].mass"), found: l.mass });
            }
            check_point(|| format!("links[{i}].com"), l.com)?;
            check_nonnegative(|| format!("links[{i}].inertia"), l.inertia)?;
            length[i + 1] = l.length;
            mass[i + 1] = l.mass;
            com[i + 1] = l.com;
            inertia[i + 1] = l.inertia;
        }

        let names: Vec<String> =
            std::iter::once(spec.base.name.clone()).chain(spec.links.iter().map(|l| l.name.clone())).collect();
        let resolve = |argument: String, r: &BodyRef| -> Result<usize> {
            match r {
                BodyRef::Index(i) if *i <= n => Ok(*i),
                BodyRef::Index(i) => Err(Error::BodyIndexOutOfRange { argument, max: n, found: *i }),
                BodyRef::Name(s) => names.iter().position(|b| b == s).ok_or_else(|| Error::UnknownBody {
                    argument,
                    name: s.clone(),
                    known: names.clone(),
                }),
            }
        };

        let mut muscles = Vec::with_capacity(spec.muscles.len());
        for (mi, m) in spec.muscles.iter().enumerate() {
            let a = resolve(format!("muscles[{mi}].origin"), &m.origin.link)?;
            let b = resolve(format!("muscles[{mi}].insertion"), &m.insertion.link)?;
            check_point(|| format!("muscles[{mi}].origin.point"), m.origin.point)?;
            check_point(|| format!("muscles[{mi}].insertion.point"), m.insertion.point)?;
            if a == b {
                return Err(Error::MuscleOnOneBody { index: mi, muscle: m.name.clone(), body: names[a].clone() });
            }
            if let Some(f) = m.max_force {
                check_finite(|| format!("muscles[{mi}].max_force"), f)?;
                if f <= 0.0 {
                    return Err(Error::NonPositive {
                        argument: format!("muscles[{mi}].max_force"),
                        unit: "N",
                        found: f,
                    });
                }
            }
            let (proximal, proximal_point, distal, distal_point) = if a < b {
                (a, m.origin.point, b, m.insertion.point)
            } else {
                (b, m.insertion.point, a, m.origin.point)
            };
            muscles.push(ResolvedMuscle { proximal, proximal_point, distal, distal_point });
        }

        let mut contact_body = Vec::with_capacity(spec.contacts.len());
        let mut contact_point = Vec::with_capacity(spec.contacts.len());
        for (ci, c) in spec.contacts.iter().enumerate() {
            contact_body.push(resolve(format!("contacts[{ci}].link"), &c.link)?);
            check_point(|| format!("contacts[{ci}].point"), c.point)?;
            contact_point.push(c.point);
        }

        Ok(Chain { spec, n, length, mass, com, inertia, muscles, contact_body, contact_point })
    }

    /// The description this chain was built from.
    pub fn spec(&self) -> &ChainSpec {
        &self.spec
    }
    /// Number of links `n` (the base not counted).
    pub fn n_links(&self) -> usize {
        self.n
    }
    /// Number of muscles `M`.
    pub fn n_muscles(&self) -> usize {
        self.muscles.len()
    }
    /// Number of contacts `C`.
    pub fn n_contacts(&self) -> usize {
        self.contact_body.len()
    }
    /// World-frame gravity.
    pub fn gravity(&self) -> [f64; 2] {
        self.spec.gravity
    }
    /// Link names, proximal to distal (the base excluded).
    pub fn link_names(&self) -> Vec<&str> {
        self.spec.links.iter().map(|l| l.name.as_str()).collect()
    }
    /// The base's name.
    pub fn base_name(&self) -> &str {
        &self.spec.base.name
    }
    /// Body names, base first.
    pub fn body_names(&self) -> Vec<&str> {
        std::iter::once(self.base_name()).chain(self.spec.links.iter().map(|l| l.name.as_str())).collect()
    }
    /// Name of body `i` (0 is the base), if there is such a body.
    pub fn body_name(&self, i: usize) -> Option<&str> {
        match i {
            0 => Some(self.base_name()),
            i => self.spec.links.get(i - 1).map(|l| l.name.as_str()),
        }
    }
    /// Muscle names, in input order.
    pub fn muscle_names(&self) -> Vec<&str> {
        self.spec.muscles.iter().map(|m| m.name.as_str()).collect()
    }
    /// Contact names, in input order.
    pub fn contact_names(&self) -> Vec<&str> {
        self.spec.contacts.iter().map(|c| c.name.as_str()).collect()
    }
    /// Per-body lengths `l_i` (index 0, the base, is 0 and enters no output).
    pub fn lengths(&self) -> &[f64] {
        &self.length
    }
    /// Per-body masses `m_i` (index 0 is the base).
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }
    /// Per-body centres of mass in the body frame (index 0: the base, world frame).
    pub fn coms(&self) -> &[[f64; 2]] {
        &self.com
    }
    /// Per-body moments of inertia about the centre of mass (index 0, the base, is 0).
    pub fn inertias(&self) -> &[f64] {
        &self.inertia
    }
    /// The muscles, resolved and ordered proximal → distal end.
    pub fn muscles(&self) -> &[ResolvedMuscle] {
        &self.muscles
    }
    /// Body index of each contact.
    pub fn contact_bodies(&self) -> &[usize] {
        &self.contact_body
    }
    /// Default application point of each contact, in its body's frame.
    pub fn contact_points(&self) -> &[[f64; 2]] {
        &self.contact_point
    }
    /// The joints muscle `m` spans (1-based joint numbers; joint `k` is stored at index `k-1`),
    /// if there is such a muscle; [`Chain::muscle_index`] looks a muscle up by name.
    pub fn spanned_joints(&self, m: usize) -> Option<std::ops::RangeInclusive<usize>> {
        self.muscles.get(m).map(ResolvedMuscle::spanned_joints)
    }
    /// Index of the muscle with this name.
    pub fn muscle_index(&self, name: &str) -> Option<usize> {
        self.spec.muscles.iter().position(|m| m.name == name)
    }
    /// Index of the contact with this name.
    pub fn contact_index(&self, name: &str) -> Option<usize> {
        self.spec.contacts.iter().position(|c| c.name == name)
    }
    /// Index of the body with this name (0 is the base).
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.body_names().iter().position(|b| *b == name)
    }

    /// The names of the joints, in order (joint k at index k − 1): each link's `joint`, or its
    /// name when it has none.
    pub fn joint_names(&self) -> Vec<&str> {
        self.spec.links.iter().map(|l| l.joint.as_deref().unwrap_or(&l.name)).collect()
    }

    /// The joint (1-based) a name means: a joint's name, or a link's name, which means the
    /// joint at the link's proximal end (link k: joint k). The base's name is rejected, as no
    /// joint is proximal to the base; so is a name the chain does not have. Errors are
    /// [`Error::InvalidOption`] about `argument`.
    ///
    /// # Example
    ///
    /// ```
    /// use jointload::{Base, Chain, ChainSpec, Link};
    /// let chain = Chain::new(ChainSpec {
    ///     links: vec![Link::new("thigh", 0.4, 7.0, [0.2, 0.0], 0.1), Link::new("shank", 0.4, 3.0, [0.2, 0.0], 0.04)],
    ///     base: Base::new("pelvis", 10.0, [0.0, 0.0]),
    ///     ..Default::default()
    /// })
    /// .unwrap();
    /// assert_eq!(chain.joint_index("joint", "shank"), Ok(2)); // the knee
    /// assert_eq!(
    ///     chain.joint_index("joint", "pelvis").unwrap_err().to_string(),
    ///     "joint: expected a joint number in 1..=2 or a link name in [\"thigh\", \"shank\"] (link k: joint k), \
    ///      found \"pelvis\" (the base: no joint is proximal to it)"
    /// );
    /// ```
    pub fn joint_index(&self, argument: &str, name: &str) -> Result<usize> {
        if let Some(k) = self.spec.links.iter().position(|l| l.joint.as_deref() == Some(name)) {
            return Ok(k + 1);
        }
        match self.body_index(name) {
            Some(k) if k >= 1 => Ok(k),
            Some(_) => Err(self.invalid_joint(argument, format!("{name:?} (the base: no joint is proximal to it)"))),
            None => Err(self.invalid_joint(argument, format!("{name:?}"))),
        }
    }

    /// A joint given by its 1-based number `k`, checked to be one of the chain's joints
    /// (`1..=n`). `k` is taken as given (it may be negative), so that the error, an
    /// [`Error::InvalidOption`] about `argument`, shows it.
    pub fn joint_number(&self, argument: &str, k: i64) -> Result<usize> {
        usize::try_from(k)
            .ok()
            .filter(|k| (1..=self.n).contains(k))
            .ok_or_else(|| self.invalid_joint(argument, k.to_string()))
    }

    /// The error of a joint given as `found` that is neither a joint number nor a link name.
    fn invalid_joint(&self, argument: &str, found: String) -> Error {
        Error::InvalidOption {
            argument: argument.to_owned(),
            expected: if self.spec.links.iter().any(|l| l.joint.is_some()) {
                format!(
                    "a joint number in 1..={}, a joint name in {} or a link name in {} (link k: joint k)",
                    self.n,
                    name_list(&self.joint_names()),
                    name_list(&self.link_names())
                )
            } else {
                format!(
                    "a joint number in 1..={} or a link name in {} (link k: joint k)",
                    self.n,
                    name_list(&self.link_names())
                )
            },
            found,
        }
    }
}
