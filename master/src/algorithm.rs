//! Co-simulation algorithms and the analysis they need: component order and algebraic
//! loops, both derived from the connections and the FMUs' `ModelStructure` dependencies.
//!
//! * **Gauss–Seidel**: components step one after another; each sets its inputs from the
//!   freshest outputs. A component with direct feedthrough (an output depending on an
//!   input) must step after the component feeding that input, otherwise it would see a
//!   value one step old. Cycles through feedthrough are algebraic loops, which a
//!   non-iterative master cannot solve: they are errors.
//! * **Jacobi**: every component sets inputs from the outputs of the previous macro step,
//!   then all step. The one-step delay breaks algebraic loops, so they are only warnings.
//!
//! The stepping itself lives in [`crate::execution`], which runs the order computed here.

use std::fmt;

use crate::model_description::ModelDescription;
use crate::system::System;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Algorithm {
    /// Sequential, in dependency order; each component sees the freshest outputs.
    #[default]
    GaussSeidel,
    /// All components step in parallel on the previous macro step's outputs.
    Jacobi,
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Algorithm::GaussSeidel => "gauss-seidel",
            Algorithm::Jacobi => "jacobi",
        })
    }
}

/// Whether output `out` of a model depends directly on input `input` (value references).
/// Outputs that `ModelStructure` omits, or lists without `dependencies`, depend on
/// everything, as FMI specifies.
pub fn depends_on(md: &ModelDescription, out: u32, input: u32) -> bool {
    match md.outputs.iter().find(|u| u.value_reference == out) {
        None => true,
        Some(u) => match &u.dependencies {
            None => true,
            Some(d) => d.contains(&input),
        },
    }
}

/// An algebraic loop: a cycle of connections through direct feedthrough.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AlgebraicLoop {
    /// Component names in the loop, in declaration order.
    pub components: Vec<String>,
    /// The connections forming the loop, as `a.y -> b.u`.
    pub connections: Vec<String>,
}

impl fmt::Display for AlgebraicLoop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "algebraic loop through direct feedthrough between components {} (connections: {})",
            self.components.join(", "),
            self.connections.join(", ")
        )
    }
}

/// Finds algebraic loops on the variable level: node = connection; an edge goes from
/// connection `a` to connection `b` when `b` starts at an output that depends directly on
/// the input where `a` ends. Working on variables instead of components avoids false loops
/// between components that exchange several signals of which only some feed through.
pub fn algebraic_loops(system: &System) -> Vec<AlgebraicLoop> {
    let conns = &system.connections;
    let n = conns.len();
    let mut adj = vec![Vec::new(); n];
    for (a, ca) in conns.iter().enumerate() {
        let comp = &system.components[ca.to.component];
        let md = comp.model_description();
        let input_vr = md.variables[ca.to.variable].value_reference;
        for (b, cb) in conns.iter().enumerate() {
            if cb.from.component == ca.to.component {
                let out_vr = md.variables[cb.from.variable].value_reference;
                if depends_on(md, out_vr, input_vr) {
                    adj[a].push(b);
                }
            }
        }
    }
    let mut loops = Vec::new();
    for scc in tarjan(&adj) {
        let cyclic = scc.len() > 1 || adj[scc[0]].contains(&scc[0]);
        if !cyclic {
            continue;
        }
        let mut comps: Vec<usize> = scc.iter().map(|&c| conns[c].to.component).collect();
        comps.sort_unstable();
        comps.dedup();
        let mut members = scc.clone();
        members.sort_unstable();
        loops.push(AlgebraicLoop {
            components: comps
                .iter()
                .map(|&c| system.components[c].name.clone())
                .collect(),
            connections: members
                .iter()
                .map(|&c| {
                    format!(
                        "{} -> {}",
                        system.describe(conns[c].from),
                        system.describe(conns[c].to)
                    )
                })
                .collect(),
        });
    }
    loops
}

/// Tarjan's strongly connected components, iterative (systems may be large).
fn tarjan(adj: &[Vec<usize>]) -> Vec<Vec<usize>> {
    let n = adj.len();
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut out = Vec::new();
    let mut next = 0;
    for root in 0..n {
        if index[root] != usize::MAX {
            continue;
        }
        let mut call: Vec<(usize, usize)> = vec![(root, 0)];
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut i)) = call.last_mut() {
            if *i < adj[v].len() {
                let w = adj[v][*i];
                *i += 1;
                if index[w] == usize::MAX {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    call.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                call.pop();
                if let Some(&(parent, _)) = call.last() {
                    low[parent] = low[parent].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut scc = Vec::new();
                    loop {
                        let w = stack.pop().expect("Tarjan stack");
                        on_stack[w] = false;
                        scc.push(w);
                        if w == v {
                            break;
                        }
                    }
                    out.push(scc);
                }
            }
        }
    }
    out
}

/// The Gauss–Seidel order. Feedthrough edges (`A → B` when B has an output depending on
/// an input fed by A) must be respected; other connection edges are followed where they
/// can be, so data flows forward within one macro step; ties and cycles fall back to
/// declaration order, which makes the order predictable from the SSD.
pub fn gauss_seidel_order(system: &System) -> Vec<usize> {
    let n = system.components.len();
    let mut strong = vec![Vec::new(); n]; // predecessors
    let mut weak = vec![Vec::new(); n];
    for c in &system.connections {
        let (a, b) = (c.from.component, c.to.component);
        if a == b {
            continue;
        }
        let md = system.components[b].model_description();
        let input_vr = md.variables[c.to.variable].value_reference;
        let feedthrough = md
            .variables
            .iter()
            .filter(|v| v.causality == crate::model_description::Causality::Output)
            .any(|v| depends_on(md, v.value_reference, input_vr));
        if feedthrough {
            strong[b].push(a);
        }
        weak[b].push(a);
    }
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let ready = |c: usize| !done[c] && strong[c].iter().all(|&p| done[p]);
        let pick = (0..n)
            .find(|&c| ready(c) && weak[c].iter().all(|&p| done[p] || p == c))
            .or_else(|| (0..n).find(|&c| ready(c)))
            .or_else(|| {
                // A component-level feedthrough cycle without a variable-level loop: break it
                // at the component with the fewest unscheduled strong predecessors.
                (0..n)
                    .filter(|&c| !done[c])
                    .min_by_key(|&c| strong[c].iter().filter(|&&p| !done[p]).count())
            })
            .expect("an unscheduled component exists");
        done[pick] = true;
        order.push(pick);
    }
    order
}

#[cfg(test)]
mod tests {
    use super::tarjan;

    #[test]
    fn tarjan_finds_cycles_and_singletons() {
        // 0 → 1 → 2 → 0, 2 → 3, 3 → 3, 4 alone
        let adj = vec![vec![1], vec![2], vec![0, 3], vec![3], vec![]];
        let mut sccs: Vec<Vec<usize>> = tarjan(&adj)
            .into_iter()
            .map(|mut s| {
                s.sort_unstable();
                s
            })
            .collect();
        sccs.sort();
        assert_eq!(sccs, vec![vec![0, 1, 2], vec![3], vec![4]]);
    }
}
