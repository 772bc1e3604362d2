//! Contribution tables: one joint output split by source, one row per sample.
//!
//! A table is read from the per-source contributions ([`mod@crate::contributions`]) and the
//! totals ([`mod@crate::inverse_dynamics`]) of one evaluation, for one joint k and one
//! [`Component`] of its loads:
//!
//! * **rows** are the samples, the batch flattened in C order (row-major, as every array of
//!   the crate);
//! * **columns** are the labels of the evaluation's sources ([`crate::source_labels`] for
//!   inverse dynamics, [`crate::induced::source_labels`] for the induced analysis; for
//!   [`Component::MuscleTorque`]: the muscle labels only, `muscle:<name>`), then `"total"`:
//!   the output itself at joint k when it was computed, else the sum of the parts;
//! * **values** are N for the force components, N·m for the torques.
//!
//! The world-frame components read the arrays as they are. [`Component::Compression`] and
//! [`Component::Shear`] resolve the joint force and each source's part of it on one side of
//! the joint with [`resolve_joint_forces`]; the map is linear, so the resolved parts still add
//! up to the resolved total.

use crate::contributions::Source;
use crate::error::{Error, Extent, Result};
use crate::frames::{resolve_joint_forces, Side};
use crate::model::Chain;
use crate::outputs::{Dims, Output};

/// The per-sample part of a joint output that a table shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Component {
    /// `joint_torque`, N·m.
    Torque,
    /// The X component of `joint_force` (world frame, the force on body k − 1), N.
    ForceX,
    /// The Y component of `joint_force`, N.
    ForceY,
    /// The compression of `joint_force` in a link frame ([`resolve_joint_forces`]), N.
    Compression,
    /// The shear of `joint_force` in a link frame ([`resolve_joint_forces`]), N.
    Shear,
    /// `muscle_torque`, split by muscle, N·m.
    MuscleTorque,
}

impl Component {
    /// Every component, in the order of their names in messages.
    pub const ALL: [Component; 6] = [
        Component::Torque,
        Component::ForceX,
        Component::ForceY,
        Component::Compression,
        Component::Shear,
        Component::MuscleTorque,
    ];

    /// Its name: `torque`, `force_x`, `force_y`, `compression`, `shear`, `muscle_torque`.
    pub fn name(self) -> &'static str {
        match self {
            Component::Torque => "torque",
            Component::ForceX => "force_x",
            Component::ForceY => "force_y",
            Component::Compression => "compression",
            Component::Shear => "shear",
            Component::MuscleTorque => "muscle_torque",
        }
    }

    /// The component with this name, or an [`Error::InvalidOption`] about `component`.
    ///
    /// ```
    /// use jointload::table::Component;
    /// assert_eq!(Component::parse("shear"), Ok(Component::Shear));
    /// assert_eq!(
    ///     Component::parse("force").unwrap_err().to_string(),
    ///     "component: expected \"torque\", \"force_x\", \"force_y\", \"compression\", \"shear\" or \
    ///      \"muscle_torque\", found \"force\""
    /// );
    /// ```
    pub fn parse(s: &str) -> Result<Component> {
        Component::ALL.into_iter().find(|c| c.name() == s).ok_or_else(|| {
            let names: Vec<String> = Component::ALL.iter().map(|c| format!("{:?}", c.name())).collect();
            let (last, rest) = names.split_last().expect("there are components");
            Error::InvalidOption {
                argument: "component".to_owned(),
                expected: format!("{} or {last}", rest.join(", ")),
                found: format!("{s:?}"),
            }
        })
    }

    /// Whether it is resolved in a link frame (compression, shear): only these take a side
    /// and a frame angle.
    pub fn in_link_frame(self) -> bool {
        matches!(self, Component::Compression | Component::Shear)
    }

    /// The contribution output its parts are read from.
    pub fn contributions(self) -> Output {
        match self {
            Component::Torque => Output::JointTorqueContributions,
            Component::MuscleTorque => Output::MuscleTorqueContributions,
            _ => Output::JointForceContributions,
        }
    }

    /// The output its total is read from.
    pub fn total(self) -> Output {
        match self {
            Component::Torque => Output::JointTorque,
            Component::MuscleTorque => Output::MuscleTorque,
            _ => Output::JointForce,
        }
    }
}

/// Which joints a total holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Totals {
    /// Every joint (`N × n`, or `N × n × 2`): the totals of inverse dynamics.
    #[default]
    AllJoints,
    /// The selected joints, in the order of the contribution rows (`N × J`, or `N × J × 2`):
    /// the totals of the induced analysis.
    SelectedJoints,
}

/// The arrays of one evaluation a table is read from.
#[derive(Debug, Clone, Copy)]
pub struct Arrays<'a> {
    /// `N × n` absolute link angles of the samples (the link frames of compression and shear;
    /// N is taken from it).
    pub theta: &'a [f64],
    /// The J joints (1-based) of the contribution rows.
    pub joints: &'a [usize],
    /// The S sources of the contributions' source axis, in order.
    pub sources: &'a [Source],
    /// The component's [`Component::contributions`] output: `N × J × S` (joint torque),
    /// `N × J × S × 2` (joint force) or `N × J × M` (muscle torque).
    pub contributions: &'a [f64],
    /// The component's total (`N × n`, or `N × n × 2` for the joint force; over the selected
    /// joints with [`Totals::SelectedJoints`]), if it was computed; without it the total is
    /// the sum of the parts.
    pub total: Option<&'a [f64]>,
    /// Which joints `total` holds.
    pub totals: Totals,
}

/// A contribution table: `values` holds N rows of `columns.len()` values, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The column labels: the sources' (or the muscles') labels, then `"total"`.
    pub columns: Vec<String>,
    /// `N × columns.len()` values, one row per sample (C order), N or N·m.
    pub values: Vec<f64>,
}

/// The contribution row of joint `joint` (1-based) among `joints`, the joints the
/// contributions were computed for, or an [`Error::InvalidOption`] about `joint`.
pub fn contribution_row(joints: &[usize], joint: usize) -> Result<usize> {
    joints.iter().position(|&j| j == joint).ok_or_else(|| Error::InvalidOption {
        argument: "joint".to_owned(),
        expected: format!(
            "one of the joints the contributions were computed for, {} (joints=)",
            crate::error::fmt_shape(joints)
        ),
        found: joint.to_string(),
    })
}

/// The table of `component` at the joint of contribution row `row` (joint `joints[row]`).
///
/// `side` and `frame_angle` (rad, turning the link axis counter-clockwise; none is 0) are
/// those of [`resolve_joint_forces`] and are used only by the components
/// [`in_link_frame`](Component::in_link_frame).
///
/// Errors: a shape error when an array does not hold the values of N samples, an
/// [`Error::InvalidOption`] when `row` is not a contribution row or its joint not a joint of
/// the chain.
///
/// # Example
///
/// ```
/// use jointload::table::{contributions_table, Arrays, Component};
/// use jointload::{contributions, frames::Side, Chain, ChainSpec, Inputs, Link, Options};
/// let chain = Chain::new(ChainSpec {
///     links: vec![Link::new("a", 0.5, 2.0, [0.25, 0.0], 0.05), Link::new("b", 0.4, 1.0, [0.2, 0.0], 0.02)],
///     ..Default::default()
/// })
/// .unwrap();
/// let (th, thd, thdd) = ([0.3, 0.8], [1.0, -2.0], [5.0, 3.0]);
/// let inputs = Inputs::new(&th, &thd, &thdd);
/// let c = contributions(&chain, &inputs, &Options::default(), None).unwrap();
/// let arrays = Arrays {
///     theta: &th,
///     joints: &c.joints,
///     sources: &c.sources,
///     contributions: &c.joint_torque,
///     total: None,
///     totals: Default::default(),
/// };
/// let table = contributions_table(&chain, Component::Torque, &arrays, 1, Side::Distal, None).unwrap();
/// assert_eq!(table.columns.len(), c.sources.len() + 1);
/// assert_eq!(table.columns.last().unwrap(), "total");
/// assert_eq!(table.values.len(), table.columns.len()); // one sample
/// ```
pub fn contributions_table(
    chain: &Chain,
    component: Component,
    arrays: &Arrays<'_>,
    row: usize,
    side: Side,
    frame_angle: Option<f64>,
) -> Result<Table> {
    let n = chain.n_links();
    let Arrays { theta, joints, sources, contributions, total, totals } = *arrays;
    let big_n = crate::inputs::samples_in(chain, theta)?;
    let nj = joints.len();
    let Some(&k) = joints.get(row) else {
        return Err(Error::InvalidOption {
            argument: "row".to_owned(),
            expected: format!("a contribution row in 0..{nj}"),
            found: row.to_string(),
        });
    };
    if k == 0 || k > n {
        return Err(Error::InvalidOption {
            argument: "joints".to_owned(),
            expected: format!("joint numbers in 1..={n}"),
            found: k.to_string(),
        });
    }
    let d = Dims { selected_joints: nj, sources: sources.len(), ..Dims::of(chain) };
    let parts = component.contributions();
    let len = big_n * parts.per_sample(&d);
    if contributions.len() != len {
        return Err(Error::shape(
            parts.name(),
            Extent::Values(len),
            Extent::Values(contributions.len()),
            parts.layout(),
        ));
    }
    // The total's rows: every joint (k at k − 1) or the selected ones (joint k at `row`).
    let (total_rows, total_row) = match totals {
        Totals::AllJoints => (n, k - 1),
        Totals::SelectedJoints => (nj, row),
    };
    let values = if component.contributions() == Output::JointForceContributions { 2 } else { 1 };
    if let Some(t) = total {
        let len = big_n * total_rows * values;
        if t.len() != len {
            let rows = if totals == Totals::AllJoints { "links" } else { "joints" };
            let layout = if values == 2 { format!("samples x {rows} x 2") } else { format!("samples x {rows}") };
            return Err(Error::shape(component.total().name(), Extent::Values(len), Extent::Values(t.len()), layout));
        }
    }

    let labels: Vec<String> = sources.iter().filter_map(|s| s.label(chain)).collect();
    if labels.len() != sources.len() {
        return Err(Error::InvalidOption {
            argument: "sources".to_owned(),
            expected: "sources of this chain".to_owned(),
            found: format!("{} that name no part of it", sources.len() - labels.len()),
        });
    }
    let ns = labels.len();
    // Columns: the parts (indices into the contributions' last source axis), then the total.
    let (per, mut columns): (usize, Vec<String>) = match component {
        Component::MuscleTorque => {
            let muscles = sources
                .iter()
                .zip(&labels)
                .filter(|(s, _)| matches!(s, Source::Muscle(_)))
                .map(|(_, l)| l.clone())
                .collect();
            (chain.n_muscles(), muscles)
        }
        _ => (ns, labels),
    };
    columns.push("total".to_owned());
    let width = per + 1;
    let mut values = vec![0.0; big_n * width];
    // parts(s, v) and total(s) fill the table; without a total, the sum of the parts.
    let mut fill = |parts: &dyn Fn(usize, usize) -> f64, total: Option<&dyn Fn(usize) -> f64>| {
        for s in 0..big_n {
            let row = &mut values[s * width..(s + 1) * width];
            let mut sum = 0.0;
            for (v, cell) in row[..per].iter_mut().enumerate() {
                *cell = parts(s, v);
                sum += *cell;
            }
            row[per] = total.map_or(sum, |t| t(s));
        }
    };
    let c = contributions;
    let jj = row;
    match component {
        Component::Torque | Component::MuscleTorque => {
            let total = total.map(|t| move |s: usize| t[s * total_rows + total_row]);
            fill(&|s, v| c[(s * nj + jj) * per + v], total.as_ref().map(|f| f as &dyn Fn(usize) -> f64));
        }
        Component::ForceX | Component::ForceY => {
            let xy = usize::from(component == Component::ForceY);
            let total = total.map(|t| move |s: usize| t[2 * (s * total_rows + total_row) + xy]);
            fill(&|s, v| c[2 * ((s * nj + jj) * per + v) + xy], total.as_ref().map(|f| f as &dyn Fn(usize) -> f64));
        }
        Component::Compression | Component::Shear => {
            let ci = usize::from(component == Component::Shear);
            let angles = frame_angle.map(|a| [a]);
            let angles = angles.as_ref().map(|a| a.as_slice());
            // This joint's rows of the contributions (N x 1 x S x 2) and of the total (N x 1 x 2).
            let mut rows = Vec::with_capacity(big_n * ns * 2);
            for s in 0..big_n {
                rows.extend_from_slice(&c[2 * (s * nj + jj) * ns..2 * (s * nj + jj + 1) * ns]);
            }
            let mut parts = vec![0.0; rows.len()];
            resolve_joint_forces(chain, theta, &[k], ns, &rows, side, angles, &mut parts)?;
            let total = match total {
                Some(f) => {
                    let own: Vec<f64> = (0..big_n)
                        .flat_map(|s| [f[2 * (s * total_rows + total_row)], f[2 * (s * total_rows + total_row) + 1]])
                        .collect();
                    let mut resolved = vec![0.0; own.len()];
                    resolve_joint_forces(chain, theta, &[k], 1, &own, side, angles, &mut resolved)?;
                    Some(resolved)
                }
                None => None,
            };
            let total = total.as_ref().map(|t| move |s: usize| t[2 * s + ci]);
            fill(&|s, v| parts[2 * (s * ns + v) + ci], total.as_ref().map(|f| f as &dyn Fn(usize) -> f64));
        }
    }
    Ok(Table { columns, values })
}
