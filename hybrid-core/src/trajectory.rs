//! Simulation output: samples, the event log, statistics, and CSV export.

use crate::error::Error;
use crate::model::State;
use core::fmt::{self, Debug, Display};
use std::io::Write;

/// What moves the state: one mode's field, or a sliding motion along a surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion<M> {
    /// The field of a mode.
    Mode(M),
    /// Filippov sliding on `surface` between the region modes `alpha` (on the side of the
    /// surface given by `alpha_side`, `±1`) and `beta`, with the equivalent field
    /// `v = r fα + (1 − r) fβ`, `r = fβn / (fβn − fαn)`.
    Filippov {
        /// The surface slid along.
        surface: usize,
        /// Mode on the `alpha_side` of the surface.
        alpha: M,
        /// Mode on the other side.
        beta: M,
        /// Sign of `h` in `alpha`'s region.
        alpha_side: i8,
    },
    /// Filippov sliding on the intersection of `count` region surfaces (2 or 3: codimension
    /// 2 or 3), with the multilinear combination `v = Σ_c w_c(λ) f_c` of the `2^count` region
    /// modes around it that is tangent to all of them (Dieci and Lopez; see the crate docs).
    Intersection {
        /// The surfaces, in increasing index (the first `count` are used).
        surfaces: [usize; 3],
        /// How many surfaces.
        count: u8,
        /// The region modes around the intersection: `modes[Σⱼ cⱼ 2ʲ]` lies on the positive
        /// side of `surfaces[j]` where `cⱼ = 1` (the first `2^count` are used).
        modes: [M; 8],
        /// Index into `modes` of the mode the motion was entered from, whose watch filters
        /// apply to the other surfaces.
        entered: u8,
        /// Which solution for the weights the motion follows: on two surfaces the root of the
        /// quadratic in `λ₀`, 0 for `(−b − √Δ)/2a`, 1 for `(−b + √Δ)/2a`, chosen where the
        /// motion begins and kept up to where it leaves the square (0 on three surfaces; see
        /// the crate docs).
        branch: u8,
    },
    /// Contact after impacts: the field of `mode` presses into the guard `surface` and the
    /// impacts accumulate, so the state stays on the guard and moves with `v = f_mode + μ d`,
    /// `d` the impact direction and `μ` the multiplier that keeps the contact (a follower
    /// riding its cam, a ball at rest on a floor; for every restitution).
    Constrained {
        /// The guard slid along.
        surface: usize,
        /// The mode whose field presses into the guard.
        mode: M,
        /// The guard's watched direction, as `±1`.
        direction: i8,
        /// Order of the contact: 1 when the field crosses the guard at a nonzero rate
        /// (`dh/dt ≠ 0`), 2 when it is tangent and its curvature presses in
        /// (`dh/dt = 0`, `d²h/dt² ≠ 0`: a position-level contact after an inelastic impact).
        order: u8,
    },
}

impl<M: Copy> Motion<M> {
    /// The mode whose field the motion continues with when sliding ends in that mode's favour,
    /// or the mode itself: for Filippov sliding the mode `alpha`.
    pub fn base_mode(&self) -> M {
        match *self {
            Motion::Mode(m) => m,
            Motion::Filippov { alpha, .. } => alpha,
            Motion::Intersection { modes, entered, .. } => modes[usize::from(entered)],
            Motion::Constrained { mode, .. } => mode,
        }
    }

    /// The surface a sliding motion slides along (`None` for a mode's field); on an
    /// intersection, the lower-indexed of its two surfaces.
    pub fn sliding_surface(&self) -> Option<usize> {
        match *self {
            Motion::Mode(_) => None,
            Motion::Intersection { surfaces, .. } => Some(surfaces[0]),
            Motion::Filippov { surface, .. } | Motion::Constrained { surface, .. } => Some(surface),
        }
    }

    /// Whether the motion slides along surface `i`.
    pub fn slides_on(&self, i: usize) -> bool {
        match *self {
            Motion::Intersection {
                surfaces, count, ..
            } => surfaces[..usize::from(count)].contains(&i),
            _ => self.sliding_surface() == Some(i),
        }
    }

    /// Whether the motion is a sliding motion.
    pub fn is_sliding(&self) -> bool {
        !matches!(self, Motion::Mode(_))
    }

    /// The number of surfaces the motion keeps the state on: 0 in a mode, 1 sliding on one
    /// surface (Filippov or constrained), `count` on an intersection.
    pub fn codimension(&self) -> usize {
        match *self {
            Motion::Mode(_) => 0,
            Motion::Filippov { .. } | Motion::Constrained { .. } => 1,
            Motion::Intersection { count, .. } => usize::from(count),
        }
    }

    /// The degrees of freedom of the motion in an `n`-dimensional state space,
    /// `max(n − codimension, 1)`: the dimension of the surface (or intersection) it moves on.
    /// Error control takes the RMS of the local error over these (see [`crate::Options`]).
    pub fn degrees_of_freedom(&self, n: usize) -> usize {
        n.saturating_sub(self.codimension()).max(1)
    }
}

impl<M: Debug> Display for Motion<M> {
    /// `A` in a mode, `sliding(A|B on 0)`, `sliding(A|B|C|D on 0&1)`, `constrained(A on 0)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Display::fmt(&self.named(|_| None), f)
    }
}

impl<M> Motion<M> {
    /// The motion for display with its surfaces named by `name` (by index where it gives
    /// `None`): `sliding(A|B on floor)`.
    pub fn named<F: Fn(usize) -> Option<&'static str>>(&self, name: F) -> NamedMotion<'_, M, F> {
        NamedMotion { motion: self, name }
    }
}

/// A [`Motion`] displayed with its surfaces named ([`Motion::named`]).
pub struct NamedMotion<'a, M, F> {
    motion: &'a Motion<M>,
    name: F,
}

impl<M: Debug, F: Fn(usize) -> Option<&'static str>> Debug for NamedMotion<'_, M, F> {
    /// As `Display`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Display::fmt(self, f)
    }
}

impl<M: Debug, F: Fn(usize) -> Option<&'static str>> Display for NamedMotion<'_, M, F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let surface = |f: &mut fmt::Formatter<'_>, i: usize| match (self.name)(i) {
            Some(name) => f.write_str(name),
            None => write!(f, "{i}"),
        };
        match self.motion {
            Motion::Mode(m) => write!(f, "{m:?}"),
            Motion::Filippov {
                surface: i,
                alpha,
                beta,
                ..
            } => {
                write!(f, "sliding({alpha:?}|{beta:?} on ")?;
                surface(f, *i)?;
                f.write_str(")")
            }
            Motion::Intersection {
                surfaces,
                count,
                modes,
                ..
            } => {
                let k = usize::from(*count);
                f.write_str("sliding(")?;
                for (c, m) in modes[..1 << k].iter().enumerate() {
                    write!(f, "{}{m:?}", if c == 0 { "" } else { "|" })?;
                }
                f.write_str(" on ")?;
                for (j, &s) in surfaces[..k].iter().enumerate() {
                    if j > 0 {
                        f.write_str("&")?;
                    }
                    surface(f, s)?;
                }
                f.write_str(")")
            }
            Motion::Constrained {
                surface: i, mode, ..
            } => {
                write!(f, "constrained({mode:?} on ")?;
                surface(f, *i)?;
                f.write_str(")")
            }
        }
    }
}

/// A point of the trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<M, const N: usize> {
    /// Time.
    pub t: f64,
    /// State.
    pub x: State<N>,
    /// Active motion.
    pub motion: Motion<M>,
}

/// Kind of an event in the log.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// A region surface crossed transversally: the mode changed, the state is continuous.
    Crossing,
    /// A guarded jump: the state was reset.
    Jump,
    /// Sliding along a surface started (Filippov, or constrained after a jump).
    SlidingStart,
    /// Sliding ended at a tangency (`r` reached 0 or 1, or the guard stopped being pressed).
    SlidingEnd,
    /// Both fields push away from the surface; the engine chose the mode on the positive side.
    Repelling,
    /// Events accumulated (Zeno); the time is the estimated accumulation time.
    Zeno,
}

impl Display for EventKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            EventKind::Crossing => "crossing",
            EventKind::Jump => "jump",
            EventKind::SlidingStart => "sliding start",
            EventKind::SlidingEnd => "sliding end",
            EventKind::Repelling => "repelling",
            EventKind::Zeno => "zeno",
        })
    }
}

/// One entry of the event log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event<M, const N: usize> {
    /// Time of the event.
    pub t: f64,
    /// Surface involved.
    pub surface: usize,
    /// What happened.
    pub kind: EventKind,
    /// Motion before.
    pub before: Motion<M>,
    /// Motion after.
    pub after: Motion<M>,
    /// State after the event.
    pub x: State<N>,
}

/// Counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Accepted steps (including steps cut short at an event; a step retried shortened to an
    /// event counts once).
    pub steps_accepted: usize,
    /// Steps rejected by error control.
    pub steps_rejected: usize,
    /// Evaluations of a mode's vector field (a sliding field costs two), including those of
    /// rejected and retried step attempts.
    pub field_evaluations: usize,
    /// Evaluations of a single switching function.
    pub surface_evaluations: usize,
    /// Entries in the event log.
    pub events: usize,
    /// Discrete transitions: events that changed the active motion or reset the state.
    pub mode_switches: usize,
    /// Total time spent in sliding motions.
    pub sliding_time: f64,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Termination<M, const N: usize> {
    /// The final time was reached.
    Completed,
    /// The run stopped at an error: the trajectory of a [`crate::Failure`], which holds the
    /// error.
    Failed,
    /// Events accumulated at `time` (estimated from the geometric decay of the intervals
    /// between the last events) and the model did not say how to continue.
    Zeno {
        /// Estimated accumulation time.
        time: f64,
        /// Surface on which the events accumulate.
        surface: usize,
        /// Mode of those events.
        mode: M,
        /// State at the last event.
        x: State<N>,
    },
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory<M, const N: usize> {
    /// Every accepted step (when `Options::save_steps`), starting with the initial point.
    pub steps: Vec<Sample<M, N>>,
    /// Dense-output samples at `Options::output_times`.
    pub outputs: Vec<Sample<M, N>>,
    /// The event log, in time order.
    pub events: Vec<Event<M, N>>,
    /// Counters.
    pub stats: Stats,
    /// The last point reached.
    pub last: Sample<M, N>,
    /// How the run ended.
    pub termination: Termination<M, N>,
}

fn write_samples<M: Debug, const N: usize, W: Write>(
    samples: &[Sample<M, N>],
    writer: W,
) -> Result<(), Error> {
    let mut w = csv::Writer::from_writer(writer);
    let mut header = vec!["t".to_string(), "motion".to_string()];
    header.extend((0..N).map(|i| format!("x{i}")));
    w.write_record(&header)?;
    for s in samples {
        let mut row = vec![format!("{:e}", s.t), s.motion.to_string()];
        row.extend(s.x.iter().map(|v| format!("{v:e}")));
        w.write_record(&row)?;
    }
    w.flush().map_err(|e| Error::Csv(e.to_string()))
}

impl<M: Copy + Debug, const N: usize> Trajectory<M, N> {
    /// Writes the accepted steps as CSV: `t, motion, x0, …, x{N-1}`.
    pub fn write_steps_csv<W: Write>(&self, writer: W) -> Result<(), Error> {
        write_samples(&self.steps, writer)
    }

    /// Writes the output-time samples as CSV: `t, motion, x0, …, x{N-1}`.
    pub fn write_outputs_csv<W: Write>(&self, writer: W) -> Result<(), Error> {
        write_samples(&self.outputs, writer)
    }

    /// Writes the event log as CSV: `t, surface, kind, before, after, x0, …, x{N-1}`.
    pub fn write_events_csv<W: Write>(&self, writer: W) -> Result<(), Error> {
        let mut w = csv::Writer::from_writer(writer);
        let mut header: Vec<String> = ["t", "surface", "kind", "before", "after"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        header.extend((0..N).map(|i| format!("x{i}")));
        w.write_record(&header)?;
        for e in &self.events {
            let mut row = vec![
                format!("{:e}", e.t),
                e.surface.to_string(),
                e.kind.to_string(),
                e.before.to_string(),
                e.after.to_string(),
            ];
            row.extend(e.x.iter().map(|v| format!("{v:e}")));
            w.write_record(&row)?;
        }
        w.flush().map_err(|e| Error::Csv(e.to_string()))
    }

    /// Events of one kind.
    pub fn events_of(&self, kind: EventKind) -> impl Iterator<Item = &Event<M, N>> {
        self.events.iter().filter(move |e| e.kind == kind)
    }
}
