//! The schedule: what the step keeps in row buffers and what it recomputes, the
//! order of the row loops, and the halo the arrays need.
//!
//! A step is one sweep over row bands. For each output row `j` it runs, in order:
//! the *stages* (loops over one row of buffered intermediates, each stage ahead of
//! `j` by its lead so that its consumers find every row they read), then the
//! *update loop* that computes every update at row `j`. Intermediates that are not
//! buffered are recomputed inline wherever they are read. Everything reads the old
//! state and writes the new, so no update waits for another: the step fuses into one
//! sweep whatever the model (its updates are explicit in time).
//!
//! Strategies: [`Strategy::Recompute`] inlines everything but a stress named by a
//! `traction` clause (free sides zero its buffered rows);
//! [`Strategy::Fused`] buffers an intermediate when it is evaluated at two or more
//! (context, offset) pairs and costs more than a read.

use crate::expr::Node;
use crate::stencil::{Access, Program, StId, constraint_values};
use std::collections::{BTreeMap, BTreeSet, HashSet};

/// How the schedule decides which intermediates to buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// Keep shared intermediates in row buffers.
    Fused,
    /// Recompute every intermediate where it is used.
    Recompute,
}

impl Strategy {
    /// The strategy with this name (`fused` or `recompute`), as the `model!` macro's
    /// `schedule = "..."` gives it.
    pub fn from_name(name: &str) -> Option<Strategy> {
        match name {
            "fused" => Some(Strategy::Fused),
            "recompute" => Some(Strategy::Recompute),
            _ => None,
        }
    }
}

/// Rows and columns a buffered intermediate is computed on, relative to the output
/// row `j` and to the interior columns `0..nx`: rows `j + rows.0 ..= j + rows.1`,
/// columns `cols.0 .. nx + cols.1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Window {
    /// First and last row, relative to the output row (both inclusive).
    pub rows: (i32, i32),
    /// Column offsets of the start (from column 0) and of the end (from column `nx`).
    pub cols: (i32, i32),
}

/// One loop over a row computing several buffered intermediates with the same window.
#[derive(Clone, Debug)]
pub struct Stage {
    /// The rows and columns every member is computed on.
    pub window: Window,
    /// Members in dependency order.
    pub members: Vec<u32>,
}

impl Stage {
    /// The stage computes row `j + lead` while the update loop is at row `j`.
    pub fn lead(&self) -> i32 {
        self.window.rows.1
    }

    /// Rows its ring buffers hold.
    pub fn ring_rows(&self) -> usize {
        (self.window.rows.1 - self.window.rows.0 + 1) as usize
    }
}

/// The plan of one step: which intermediates are buffered, in which stages, and the
/// halo.
#[derive(Clone, Debug)]
pub struct Schedule {
    /// The strategy it was made with.
    pub strategy: Strategy,
    /// Per intermediate: its stage if buffered.
    pub stage_of: Vec<Option<usize>>,
    /// Stages in the order they run within one clock tick.
    pub stages: Vec<Stage>,
    /// Halo width all arrays need.
    pub halo: usize,
    /// How far before the first output row the clock starts (>= 0).
    pub prime: i32,
}

/// A context a value is evaluated in: the update loop or a buffered intermediate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum Context {
    Update,
    Buffer(u32),
}

impl Schedule {
    /// Whether intermediate `k` is kept in a row buffer (otherwise it is recomputed
    /// where it is read).
    pub fn is_buffered(&self, k: u32) -> bool {
        self.stage_of[k as usize].is_some()
    }

    /// The schedule of `prog` under `strategy`.
    pub fn new(prog: &Program, strategy: Strategy) -> Schedule {
        let n = prog.intermediates.len();
        let mut buffered = vec![false; n];
        let mut windows: Vec<Option<Window>> = vec![None; n];
        let roots = update_roots(prog);
        // Consumers have higher indices than what they read, so deciding from the
        // last intermediate down sees every consumer decided.
        for k in (0..n as u32).rev() {
            let mut uses: BTreeSet<(Context, i32, i32)> = BTreeSet::new();
            // Treat k as buffered while looking for its uses, so they are reported.
            buffered[k as usize] = true;
            for &r in &roots {
                visit(prog, &buffered, r, 0, 0, &mut |a, di, dj| {
                    if a == k {
                        uses.insert((Context::Update, di, dj));
                    }
                });
            }
            for c in (k + 1)..n as u32 {
                if buffered[c as usize] {
                    visit(
                        prog,
                        &buffered,
                        prog.intermediates[c as usize].value,
                        0,
                        0,
                        &mut |a, di, dj| {
                            if a == k {
                                uses.insert((Context::Buffer(c), di, dj));
                            }
                        },
                    );
                }
            }
            // A stress (`traction`) is always buffered: free sides zero its rows.
            let masked = prog.intermediates[k as usize].traction_of.is_some() && !uses.is_empty();
            let worth = masked
                || (strategy == Strategy::Fused
                    && uses.len() >= 2
                    && cost(prog, prog.intermediates[k as usize].value) >= 2);
            buffered[k as usize] = worth;
            if !worth {
                continue;
            }
            let mut w: Option<Window> = None;
            for (ctx, di, dj) in uses {
                let base = match ctx {
                    Context::Update => Window {
                        rows: (0, 0),
                        cols: (0, 0),
                    },
                    Context::Buffer(c) => windows[c as usize].expect("consumers are decided first"),
                };
                let shifted = Window {
                    rows: (base.rows.0 + dj, base.rows.1 + dj),
                    cols: (base.cols.0 + di, base.cols.1 + di),
                };
                w = Some(match w {
                    None => shifted,
                    Some(o) => Window {
                        rows: (o.rows.0.min(shifted.rows.0), o.rows.1.max(shifted.rows.1)),
                        cols: (o.cols.0.min(shifted.cols.0), o.cols.1.max(shifted.cols.1)),
                    },
                });
            }
            windows[k as usize] = w;
        }
        let stages = group_stages(prog, &buffered, &windows);
        let mut stage_of = vec![None; n];
        for (s, st) in stages.iter().enumerate() {
            for &m in &st.members {
                stage_of[m as usize] = Some(s);
            }
        }
        let halo = required_halo(prog, &buffered, &windows, &roots);
        let prime = stages
            .iter()
            .map(|s| s.lead() - s.window.rows.0)
            .max()
            .unwrap_or(0)
            .max(0);
        Schedule {
            strategy,
            stage_of,
            stages,
            halo,
            prime,
        }
    }
}

/// Everything the update loop evaluates: rates and constraint values.
pub fn update_roots(prog: &Program) -> Vec<StId> {
    let mut roots = Vec::new();
    for u in &prog.updates {
        roots.extend(u.rates.iter().copied());
        for c in &u.constraints {
            roots.extend(constraint_values(&c.kind));
        }
    }
    roots
}

/// Calls `f(intermediate, di, dj)` for every buffered intermediate `root` reads,
/// looking through intermediates that are not buffered, offsets composed.
fn visit(
    prog: &Program,
    buffered: &[bool],
    root: StId,
    oi: i32,
    oj: i32,
    f: &mut dyn FnMut(u32, i32, i32),
) {
    for a in direct_accesses(prog, root) {
        if let Access::Inter { id, di, dj } = a {
            if buffered[id as usize] {
                f(id, oi + di, oj + dj);
            } else {
                visit(
                    prog,
                    buffered,
                    prog.intermediates[id as usize].value,
                    oi + di,
                    oj + dj,
                    f,
                );
            }
        }
    }
}

/// Field reads of `root` looking through unbuffered intermediates.
fn visit_reads(
    prog: &Program,
    buffered: &[bool],
    root: StId,
    oi: i32,
    oj: i32,
    f: &mut dyn FnMut(i32, i32),
) {
    for a in direct_accesses(prog, root) {
        match a {
            Access::Read { di, dj, .. } => f(oi + di, oj + dj),
            Access::Inter { id, di, dj } => {
                if !buffered[id as usize] {
                    visit_reads(
                        prog,
                        buffered,
                        prog.intermediates[id as usize].value,
                        oi + di,
                        oj + dj,
                        f,
                    );
                }
            }
        }
    }
}

fn direct_accesses(prog: &Program, root: StId) -> Vec<Access> {
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for id in prog.arena.post_order(&[root]) {
        if let Node::Leaf(a) = prog.arena.node(id)
            && seen.insert(*a)
        {
            out.push(*a);
        }
    }
    out
}

/// Operations (not reads or numbers) in an expression.
fn cost(prog: &Program, root: StId) -> usize {
    prog.arena
        .post_order(&[root])
        .into_iter()
        .filter(|&id| {
            !matches!(
                prog.arena.node(id),
                Node::Leaf(_) | Node::Num(_) | Node::Param(_) | Node::Spacing(_) | Node::Time
            )
        })
        .count()
}

/// Buffered intermediates with equal windows share a loop. (A member reads another
/// member only at its own point: a window is the union of its consumers' windows
/// shifted by the offsets they read at, so equal windows mean offset zero.)
fn group_stages(prog: &Program, buffered: &[bool], windows: &[Option<Window>]) -> Vec<Stage> {
    // Members with the same window share a loop, except that a stress (`traction`,
    // zeroed beyond free sides after its row is computed) gets a loop of its own,
    // between what it reads and what reads it: a consumer in its loop would see
    // the value before it is zeroed. Level 0: no stress upstream; 1: a stress;
    // 2: reads a stress.
    let mut level = vec![0u8; buffered.len()];
    for k in 0..buffered.len() {
        if !buffered[k] {
            continue;
        }
        if prog.intermediates[k].traction_of.is_some() {
            level[k] = 1;
            continue;
        }
        let mut downstream = false;
        visit(
            prog,
            buffered,
            prog.intermediates[k].value,
            0,
            0,
            &mut |a, _, _| {
                if level[a as usize] >= 1 {
                    downstream = true;
                }
            },
        );
        level[k] = if downstream { 2 } else { 0 };
    }
    // Where nothing in a window reads a stress, one loop does.
    let consumers: HashSet<Window> = (0..buffered.len())
        .filter(|&k| buffered[k] && level[k] == 2)
        .map(|k| windows[k].expect("buffered intermediates have a window"))
        .collect();
    for k in 0..buffered.len() {
        if buffered[k]
            && !consumers.contains(&windows[k].expect("buffered intermediates have a window"))
        {
            level[k] = 0;
        }
    }
    let mut groups: BTreeMap<(Window, u8), Vec<u32>> = BTreeMap::new();
    for k in 0..buffered.len() {
        if buffered[k] {
            let w = windows[k].expect("buffered intermediates have a window");
            groups.entry((w, level[k])).or_default().push(k as u32);
        }
    }
    // Order: a stage runs after every stage it reads from.
    let mut stages: Vec<Stage> = groups
        .into_iter()
        .map(|((window, _), members)| Stage { window, members })
        .collect();
    let mut ordered = Vec::new();
    let mut done: HashSet<u32> = HashSet::new();
    while !stages.is_empty() {
        let pos = stages
            .iter()
            .position(|s| {
                s.members.iter().all(|&m| {
                    let mut ok = true;
                    visit(
                        prog,
                        buffered,
                        prog.intermediates[m as usize].value,
                        0,
                        0,
                        &mut |a, _, _| {
                            if !done.contains(&a) && !s.members.contains(&a) {
                                ok = false;
                            }
                        },
                    );
                    ok
                })
            })
            .expect("intermediates are acyclic, so some stage is ready");
        let s = stages.remove(pos);
        done.extend(s.members.iter().copied());
        ordered.push(s);
    }
    ordered
}

fn required_halo(
    prog: &Program,
    buffered: &[bool],
    windows: &[Option<Window>],
    roots: &[StId],
) -> usize {
    let mut h = 0i32;
    let mut take = |w: Window, di: i32, dj: i32| {
        h = h
            .max(-(w.rows.0 + dj))
            .max(w.rows.1 + dj)
            .max(-(w.cols.0 + di))
            .max(w.cols.1 + di);
    };
    let update = Window {
        rows: (0, 0),
        cols: (0, 0),
    };
    for &r in roots {
        visit_reads(prog, buffered, r, 0, 0, &mut |di, dj| take(update, di, dj));
    }
    for (k, w) in windows.iter().enumerate() {
        if let (true, Some(w)) = (buffered[k], w) {
            // The window itself must fit: its loop runs over these columns and rows.
            take(*w, 0, 0);
            visit_reads(
                prog,
                buffered,
                prog.intermediates[k].value,
                0,
                0,
                &mut |di, dj| take(*w, di, dj),
            );
        }
    }
    // Derived quantities (the `let`s) are evaluated with everything inline on the interior.
    let none = vec![false; buffered.len()];
    for inter in prog
        .intermediates
        .iter()
        .filter(|i| matches!(i.origin, crate::stencil::Origin::Let(_)))
    {
        visit_reads(prog, &none, inter.value, 0, 0, &mut |di, dj| {
            take(update, di, dj)
        });
    }
    h.max(0) as usize
}
