//! Criterion micro-benchmarks of the built-in checker and the exact front on the vineyard's Example 3
//! plan (`cargo bench --bench native`).

use criterion::{Criterion, criterion_group, criterion_main};
use orchestrate::checker::Composition;
use orchestrate::checker::native::NativeChecker;
use orchestrate::model::RetryModel;
use orchestrate::search::{Evaluator, exact};
use std::hint::black_box;
use std::path::Path;

fn model() -> RetryModel {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mission = orchestrate::files::read_mission(&root.join("specs/vineyard.json")).unwrap();
    RetryModel::new(
        &mission,
        &orchestrate::files::read_json::<orchestrate::plan::Plan>(&root.join("tests/fixtures/example3-plan.json"))
            .unwrap(),
    )
    .unwrap()
}

fn benches(c: &mut Criterion) {
    let model = model();
    let attempts = vec![model.max_attempts()];
    c.bench_function("native evaluation (vineyard, uncached)", |b| {
        b.iter(|| {
            let mut native = NativeChecker;
            Evaluator::new(&model, &mut native, Composition::PerAgent).evaluate(black_box(&attempts)).unwrap()
        })
    });
    c.bench_function("exact Pareto front (vineyard)", |b| {
        b.iter(|| {
            exact::pareto_front(black_box(&model), exact::SEARCH_BUDGET, &orchestrate::workers::clock::monotonic())
        })
    });
}

criterion_group!(native, benches);
criterion_main!(native);
