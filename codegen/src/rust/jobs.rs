//! The job queue of the emitting threads: each function is lowered, built and formatted by
//! one thread of the generator's pool, the largest first, and its text goes to its own slot,
//! so the output does not depend on scheduling.

use super::frame::table_entry_text;
use super::*;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What the items around the functions need of a lowered function.
#[derive(Clone, Copy)]
pub(super) struct Summary {
    pub(super) ops: OpCount,
    /// The functions of `mod math` it calls, a bit set over [`math::FUNCTIONS`].
    pub(super) math: u32,
}

/// The work shared by the emitting threads: each takes the next function to lower, build
/// and format until none is left, and leaves its result in the function's slot, so the
/// output does not depend on scheduling.
pub(super) struct Jobs<'a> {
    spec: &'a ModelSpec,
    functions: &'a [GeneratedFunction],
    /// The functions in the order they are taken: the largest first.
    order: Vec<usize>,
    next: AtomicUsize,
    /// Each function's summary, its text and that of its entry in the `FUNCTIONS` table,
    /// once they are formatted.
    done: Vec<OnceLock<Done>>,
    /// [`crate::Options::dense_limit`].
    dense_limit: usize,
}

/// A function lowered and formatted: its summary, then its text and that of its entry in
/// the `FUNCTIONS` table (or why they could not be printed).
pub(super) type Done = (Summary, Result<(String, String), crate::Error>);

impl<'a> Jobs<'a> {
    fn new(spec: &'a ModelSpec, functions: &'a [GeneratedFunction]) -> Self {
        // How big each function is, in nodes it reaches: its cost, roughly, before it is
        // lowered.
        let sizes: Vec<usize> = functions
            .iter()
            .map(|f| {
                let roots: Vec<_> = f
                    .blocks
                    .iter()
                    .flat_map(|b| b.nodes.iter().copied())
                    .collect();
                spec.graph.reachable(&roots).len()
            })
            .collect();
        let mut order: Vec<usize> = (0..functions.len()).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(sizes[i]));
        Jobs {
            spec,
            functions,
            order,
            next: AtomicUsize::new(0),
            done: functions.iter().map(|_| OnceLock::new()).collect(),
            dense_limit: crate::sparse::SPARSE_ONLY_ENTRIES,
        }
    }

    /// Takes jobs until none is left.
    fn work(&self) {
        let mut printer = Printer::new(self.spec);
        printer.dense_limit = self.dense_limit;
        while let Some(&i) = self.order.get(self.next.fetch_add(1, Ordering::Relaxed)) {
            let function = &self.functions[i];
            let program = compile_function(&self.spec.graph, function);
            let lowered = Compiled { function, program };
            let _ = self.done[i].set(print(&printer, &lowered, self.functions.len(), |p, l| {
                p.function(l)
            }));
        }
    }
}

/// One lowered function of `n` formatted, with its entry of the `FUNCTIONS` table.
pub(super) fn print(printer: &Printer, l: &Compiled, n: usize, function: FunctionText) -> Done {
    let summary = Summary {
        ops: l.program.ops,
        math: math_mask(&l.program),
    };
    let text = function(printer, l).map(|text| {
        let entry = table_entry_text(printer, l.function, summary.ops.total(), n);
        (text, entry)
    });
    (summary, text)
}

/// Every function of a model lowered and formatted, with its entry of the `FUNCTIONS`
/// table, waiting for the items around them (see [`assemble_file`]).
pub(crate) struct Printed {
    pub(super) done: Vec<Done>,
}

impl Printed {
    /// Operation count of each function, in order.
    pub(crate) fn operations(&self) -> Vec<OpCount> {
        self.done.iter().map(|(s, _)| s.ops).collect()
    }
}

/// Lowers, builds and formats every function, largest first, on as many threads of the
/// generator's pool as there are (it must run on one). Each result goes to the function's
/// slot, so the output does not depend on scheduling.
pub(crate) fn lower_and_print(
    spec: &ModelSpec,
    functions: &[GeneratedFunction],
    dense_limit: usize,
) -> Printed {
    let mut jobs = Jobs::new(spec, functions);
    jobs.dense_limit = dense_limit;
    let helpers = rayon::current_num_threads().min(functions.len()).max(1) - 1;
    rayon::scope(|s| {
        for _ in 0..helpers {
            s.spawn(|_| jobs.work());
        }
        jobs.work();
    });
    Printed {
        done: jobs
            .done
            .into_iter()
            .map(|d| {
                // Every slot is filled once the scope has ended (a panic would have ended
                // the generation).
                d.into_inner().unwrap_or_else(|| {
                    let ops = OpCount::default();
                    let lost = crate::Error::Internal("a function was not printed".into());
                    (Summary { ops, math: 0 }, Err(lost))
                })
            })
            .collect(),
    }
}
