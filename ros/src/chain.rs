//! Frames chained as tf2 chains them: the recorded transforms make a tree (each frame has one
//! parent), and the pose of one frame in another at an instant is the product of the edges on
//! the path between them, each dynamic edge interpolated at that instant (Slerp for the
//! rotation, linear for the translation) and never extrapolated.

use std::collections::{BTreeSet, HashMap};

use handeye_solver::Pose;
use handeye_solver::time::interpolate;

use crate::bag::Recorded;

/// Why a chain of frames could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// A frame asked for is in no transform.
    #[error("frame {frame:?} is in no transform on /tf or /tf_static (the frames there: {known})")]
    UnknownFrame {
        /// The frame.
        frame: String,
        /// The frames the bag has, comma-separated.
        known: String,
    },
    /// Two frames are in different trees.
    #[error("no chain of transforms joins {from:?} and {to:?}: they are in separate trees")]
    NotConnected {
        /// The first frame.
        from: String,
        /// The second.
        to: String,
    },
    /// A frame has two parents, or one frame is both static and dynamic.
    #[error("{reason}")]
    NotATree {
        /// What breaks the tree.
        reason: String,
    },
    /// A transform's rotation is not a unit quaternion, or its translation is not finite.
    #[error("the transform at {stamp_ns} ns: {reason}")]
    BadTransform {
        /// Its stamp, nanoseconds.
        stamp_ns: i64,
        /// What is wrong.
        reason: String,
    },
    /// Every edge between the frames is static: the pose never changes.
    #[error(
        "the chain from {from:?} to {to:?} is static (only /tf_static): its pose does not \
         change in this bag"
    )]
    Static {
        /// The first frame.
        from: String,
        /// The second.
        to: String,
    },
}

/// One frame's pose in its parent over time.
#[derive(Debug, Clone)]
struct Edge {
    parent: String,
    is_static: bool,
    /// Stamps (nanoseconds, increasing) and `T_parent_child` at each.
    stamps_ns: Vec<i64>,
    poses: Vec<Pose>,
}

impl Edge {
    /// `T_parent_child` at `t_ns`: a static edge's pose at any time; a dynamic one's sample at
    /// that stamp, or interpolated between the samples about it, `None` outside them.
    fn at(&self, t_ns: i64) -> Option<Pose> {
        if self.is_static {
            return self.poses.first().copied();
        }
        match self.stamps_ns.binary_search(&t_ns) {
            Ok(k) => Some(self.poses[k]),
            Err(0) => None,
            Err(k) if k == self.stamps_ns.len() => None,
            Err(k) => {
                let (t0, t1) = (self.stamps_ns[k - 1], self.stamps_ns[k]);
                let u = (t_ns - t0) as f64 / (t1 - t0) as f64;
                Some(interpolate(&self.poses[k - 1], &self.poses[k], u))
            }
        }
    }
}

/// The transform tree of a bag.
#[derive(Debug, Clone)]
pub struct TfTree {
    /// Each child frame's edge to its parent.
    edges: HashMap<String, Edge>,
}

/// A chain's poses at the instants it changes.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSamples {
    /// Stamps, nanoseconds since the epoch, increasing.
    pub stamps_ns: Vec<i64>,
    /// The pose of the chain's last frame in its first (`T_from_to`) at each stamp.
    pub poses: Vec<Pose>,
    /// Stamps of the chain's driving edge at which another dynamic edge of it had no sample
    /// about, left out.
    pub left_out: usize,
}

impl TfTree {
    /// The tree of `recorded`, checked: one parent per frame, each frame static or dynamic,
    /// unit rotations.
    pub fn new(recorded: &[Recorded]) -> Result<Self, ChainError> {
        let mut edges: HashMap<String, Edge> = HashMap::new();
        for r in recorded {
            let t = &r.transform;
            let stamp_ns = t.stamp.nanoseconds();
            let pose = t
                .pose()
                .map_err(|reason| ChainError::BadTransform { stamp_ns, reason })?;
            let edge = edges.entry(t.child.clone()).or_insert_with(|| Edge {
                parent: t.parent.clone(),
                is_static: r.is_static,
                stamps_ns: Vec::new(),
                poses: Vec::new(),
            });
            if edge.parent != t.parent {
                return Err(ChainError::NotATree {
                    reason: format!(
                        "frame {:?} has two parents, {:?} and {:?} (at {stamp_ns} ns); a tf tree \
                         gives each frame one",
                        t.child, edge.parent, t.parent
                    ),
                });
            }
            if edge.is_static != r.is_static {
                return Err(ChainError::NotATree {
                    reason: format!(
                        "frame {:?} is on both /tf and /tf_static; it is one or the other",
                        t.child
                    ),
                });
            }
            if r.is_static {
                // A static transform republished replaces the one before.
                edge.stamps_ns = vec![stamp_ns];
                edge.poses = vec![pose];
            } else {
                edge.stamps_ns.push(stamp_ns);
                edge.poses.push(pose);
            }
        }
        for edge in edges.values_mut() {
            let mut order: Vec<usize> = (0..edge.stamps_ns.len()).collect();
            // Stable: of samples at one stamp, the last recorded is kept.
            order.sort_by_key(|&k| edge.stamps_ns[k]);
            let mut stamps = Vec::with_capacity(order.len());
            let mut poses: Vec<Pose> = Vec::with_capacity(order.len());
            for k in order {
                if stamps.last() == Some(&edge.stamps_ns[k]) {
                    if let Some(last) = poses.last_mut() {
                        *last = edge.poses[k];
                    }
                } else {
                    stamps.push(edge.stamps_ns[k]);
                    poses.push(edge.poses[k]);
                }
            }
            edge.stamps_ns = stamps;
            edge.poses = poses;
        }
        let tree = Self { edges };
        for child in tree.edges.keys() {
            tree.ancestors(child)?;
        }
        Ok(tree)
    }

    /// Every frame the tree names, sorted.
    pub fn frames(&self) -> BTreeSet<&str> {
        self.edges
            .iter()
            .flat_map(|(child, e)| [child.as_str(), e.parent.as_str()])
            .collect()
    }

    /// `frame` and its ancestors up to its tree's root.
    fn ancestors<'a>(&'a self, frame: &'a str) -> Result<Vec<&'a str>, ChainError> {
        let mut path = vec![frame];
        let mut at = frame;
        while let Some(edge) = self.edges.get(at) {
            at = &edge.parent;
            if path.contains(&at) {
                path.push(at);
                return Err(ChainError::NotATree {
                    reason: format!("the transforms form a loop: {}", path.join(" -> ")),
                });
            }
            path.push(at);
        }
        Ok(path)
    }

    /// The edges from `from` to `to`: those walked up from `from` (inverted) and those walked
    /// down to `to`.
    fn path<'a>(
        &'a self,
        from: &'a str,
        to: &'a str,
    ) -> Result<(Vec<&'a Edge>, Vec<&'a Edge>), ChainError> {
        let frames = self.frames();
        if let Some(frame) = [from, to].into_iter().find(|f| !frames.contains(f)) {
            return Err(ChainError::UnknownFrame {
                frame: frame.to_owned(),
                known: frames.into_iter().collect::<Vec<_>>().join(", "),
            });
        }
        let up = self.ancestors(from)?;
        let down = self.ancestors(to)?;
        let common =
            up.iter()
                .position(|f| down.contains(f))
                .ok_or_else(|| ChainError::NotConnected {
                    from: from.to_owned(),
                    to: to.to_owned(),
                })?;
        let root = up[common];
        let edge = |f: &str| &self.edges[f];
        let up_edges = up[..common].iter().map(|f| edge(f)).collect();
        let below = down.iter().position(|f| *f == root).unwrap_or(down.len());
        let down_edges = down[..below].iter().rev().map(|f| edge(f)).collect();
        Ok((up_edges, down_edges))
    }

    /// `T_from_to` at every stamp of the chain's dynamic edge with the fewest samples (the
    /// others interpolated there; stamps where one cannot be are left out and counted).
    pub fn samples(&self, from: &str, to: &str) -> Result<ChainSamples, ChainError> {
        let (up, down) = self.path(from, to)?;
        let driving = up
            .iter()
            .chain(&down)
            .filter(|e| !e.is_static)
            .min_by_key(|e| e.stamps_ns.len())
            .ok_or_else(|| ChainError::Static {
                from: from.to_owned(),
                to: to.to_owned(),
            })?;
        let mut out = ChainSamples {
            stamps_ns: Vec::new(),
            poses: Vec::new(),
            left_out: 0,
        };
        for &t in &driving.stamps_ns {
            let pose = (|| {
                let mut pose = Pose::identity();
                for e in &up {
                    pose *= e.at(t)?.inverse();
                }
                for e in &down {
                    pose *= e.at(t)?;
                }
                Some(pose)
            })();
            match pose {
                Some(p) => {
                    out.stamps_ns.push(t);
                    out.poses.push(p);
                }
                None => out.left_out += 1,
            }
        }
        Ok(out)
    }
}
