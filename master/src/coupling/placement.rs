//! Placing the elements at start so that every hinge closes, whatever order
//! the layout lists them in.
//!
//! In initialization mode, for each hinge in chain order from the root (an
//! element not towed: no ball hitch pulls it at its front port `D_hf`; the
//! tractor; of several, the first in the layout), the follower's heading parameter `yaw0` is set to the leader's
//! heading (unless the layout sets `yaw0` itself), then its `x0`, `y0` are
//! shifted by the horizontal gap between the two ports, and the ports are
//! read again to verify that the gap closed. FMI 2.0 allows setting
//! parameters of `variability="fixed"` with `initial="exact"` in
//! initialization mode. The bodies start at their static ride heights, so a
//! vertical gap remains when the two hitch heights differ; when the
//! follower's port has a height parameter `PORT.pz` that the layout does not
//! set, placement moves the follower's hitch point up or down to meet the
//! leader's (as a towed implement's tongue is set to the drawbar height);
//! otherwise the hinge spring takes up the difference in the first moments.

use std::collections::VecDeque;

use super::hinge::yaw_of;
use crate::layout::HingeKind;
use crate::resolved::{PortVrs, ResolvedElement, ResolvedHinge};
use crate::slave::{Slave, SlaveError};

/// What placement did to one element.
#[derive(Debug, Clone, PartialEq)]
pub struct Move {
    pub element: usize,
    /// Through which hinge it was placed.
    pub hinge: usize,
    pub dx: f64,
    pub dy: f64,
    pub dyaw: f64,
    /// Change of the follower's port height parameter `PORT.pz`, m.
    pub dz_port: f64,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Placement {
    pub moves: Vec<Move>,
    /// Hinges in the order they were closed.
    pub order: Vec<usize>,
    /// Per hinge, the 3-D gap between its ports after placement, m.
    pub gaps: Vec<f64>,
}

/// A placement failure: which element and why.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlaceError {
    #[error(transparent)]
    Slave(#[from] SlaveError),
    #[error("element '{element}': {message}")]
    NotPlaced { element: String, message: String },
}

/// Tolerance of the horizontal gap after placement, m.
pub const PLACEMENT_TOLERANCE: f64 = 1e-6;

fn read_port(s: &mut dyn Slave, p: &PortVrs) -> Result<([f64; 3], Option<[f64; 4]>), SlaveError> {
    let mut pos = [0.0; 3];
    s.get_real(&p.pos, &mut pos)?;
    let q = match &p.quat {
        Some(vrs) => {
            let mut q = [0.0; 4];
            s.get_real(vrs, &mut q)?;
            Some(q)
        }
        None => None,
    };
    Ok((pos, q))
}

/// The order in which hinges are closed: breadth first from the roots.
/// Returns (hinge, leader element, follower element) for each tree hinge.
pub fn chain_order(n_elements: usize, hinges: &[ResolvedHinge]) -> Vec<(usize, usize, usize)> {
    // towed: pulled by a ball hitch at its front port. A rigid mount makes
    // one unit of two bodies, either may lead (layout order decides).
    let towed = |e: usize| {
        hinges.iter().any(|h| {
            h.spec.kind == HingeKind::Ball
                && ((h.from.element == e && h.spec.from.variable == "D_hf")
                    || (h.to.element == e && h.spec.to.variable == "D_hf"))
        })
    };
    let mut roots: Vec<usize> = (0..n_elements).filter(|&e| !towed(e)).collect();
    // elements that are never a hinge's `to` come next, then the rest
    roots
        .extend((0..n_elements).filter(|&e| towed(e) && !hinges.iter().any(|h| h.to.element == e)));
    roots.extend(0..n_elements);
    let mut placed = vec![false; n_elements];
    let mut used = vec![false; hinges.len()];
    let mut order = Vec::new();
    for root in roots {
        if placed[root] {
            continue;
        }
        placed[root] = true;
        let mut queue = VecDeque::from([root]);
        while let Some(leader) = queue.pop_front() {
            for (k, h) in hinges.iter().enumerate() {
                if used[k] {
                    continue;
                }
                let follower = if h.from.element == leader {
                    h.to.element
                } else if h.to.element == leader {
                    h.from.element
                } else {
                    continue;
                };
                used[k] = true;
                if placed[follower] {
                    continue; // closes a loop: nothing left to move
                }
                placed[follower] = true;
                order.push((k, leader, follower));
                queue.push_back(follower);
            }
        }
    }
    order
}

/// Place the followers. `slaves[i]` is element `i`, in initialization mode.
pub fn place(
    slaves: &mut [&mut dyn Slave],
    elements: &[ResolvedElement],
    hinges: &[ResolvedHinge],
) -> Result<Placement, PlaceError> {
    let mut out = Placement {
        gaps: vec![0.0; hinges.len()],
        ..Placement::default()
    };
    for (k, leader, follower) in chain_order(elements.len(), hinges) {
        let h = &hinges[k];
        let (lead, follow) = if h.from.element == leader {
            (&h.from, &h.to)
        } else {
            (&h.to, &h.from)
        };
        let (lport, fport, fpz) = (&lead.port, &follow.port, follow.pz);
        out.order.push(k);
        let Some(pv) = elements[follower].placement else {
            continue; // warned about at check time
        };
        let name = &elements[follower].name;
        let (lp, lq) = read_port(&mut *slaves[leader], lport)?;
        let fs = &mut *slaves[follower];
        // heading first: turning the body moves its port
        let mut dyaw = 0.0;
        if let (Some(yaw_vr), false, Some(lq)) = (pv.yaw0, pv.yaw0_given, lq) {
            let (_, fq) = read_port(fs, fport)?;
            if let Some(fq) = fq {
                let d = yaw_of(lq) - yaw_of(fq);
                let d = (d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                if d.abs() > 1e-12 {
                    let mut yaw0 = [0.0];
                    fs.get_real(&[yaw_vr], &mut yaw0)?;
                    fs.set_real(&[yaw_vr], &[yaw0[0] + d])?;
                    dyaw = d;
                }
            }
        }
        let (fp, _) = read_port(fs, fport)?;
        let (dx, dy) = (lp[0] - fp[0], lp[1] - fp[1]);
        let mut xy = [0.0; 2];
        fs.get_real(&[pv.x0, pv.y0], &mut xy)?;
        fs.set_real(&[pv.x0, pv.y0], &[xy[0] + dx, xy[1] + dy])?;
        let (fp2, _) = read_port(fs, fport)?;
        let rest = ((lp[0] - fp2[0]).powi(2) + (lp[1] - fp2[1]).powi(2)).sqrt();
        let tolerance = PLACEMENT_TOLERANCE.max(1e-9 * lp[0].abs().max(lp[1].abs()));
        if rest.is_nan() || rest > tolerance {
            return Err(PlaceError::NotPlaced {
                element: name.clone(),
                message: format!(
                    "setting x0, y0 in initialization mode did not move its port '{}' onto the \
                     leader's (horizontal gap {rest:.3e} m after the shift by ({dx:.4}, {dy:.4}) m)",
                    h.port_name(follower)
                ),
            });
        }
        let mut dz_port = 0.0;
        if let Some(pz_vr) = fpz {
            let dz = lp[2] - fp2[2];
            if dz.abs() > 1e-12 {
                let mut pz = [0.0];
                fs.get_real(&[pz_vr], &mut pz)?;
                fs.set_real(&[pz_vr], &[pz[0] + dz])?;
                dz_port = dz;
            }
        }
        out.moves.push(Move {
            element: follower,
            hinge: k,
            dx,
            dy,
            dyaw,
            dz_port,
        });
    }
    for (k, h) in hinges.iter().enumerate() {
        let (a, _) = read_port(&mut *slaves[h.from.element], &h.from.port)?;
        let (b, _) = read_port(&mut *slaves[h.to.element], &h.to.port)?;
        out.gaps[k] =
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    }
    Ok(out)
}
