use super::test_problems::*;
use super::*;

#[test]
fn bounds_are_validated_and_named() {
    assert!(matches!(
        Bounds::new(&[("a", 1.0, 1.0)]),
        Err(IdentError::InvalidBounds { .. })
    ));
    assert!(Bounds::new(&[("a", 0.0, f64::INFINITY)]).is_err());
    let b = Bounds::new(&[("j", 0.0, 1.0), ("tc", -1.0, 1.0)]).unwrap();
    let e = b.check(&[0.5, 2.0]).unwrap_err().to_string();
    assert!(e.contains("`tc`") && e.contains("[-1, 1]"), "{e}");
    let mut x = [f64::NAN, 5.0];
    b.clamp(&mut x);
    assert_eq!(x.map(f64::to_bits), [0.0f64.to_bits(), 1.0f64.to_bits()]);
    assert!(b.contains(&x));
}

#[test]
fn executor_counts_observes_and_stops() {
    let p = Rosenbrock::new(3);
    let mut seen = Vec::new();
    let r = Executor::new(&p, DifferentialEvolution::default())
        .budget(Budget::iterations(5))
        .observe(2, |pr: &Progress<'_>| {
            seen.push((pr.iteration, pr.evaluations));
            Control::Continue
        })
        .run()
        .unwrap();
    assert_eq!(r.termination, Termination::MaxIterations);
    assert_eq!(r.iterations, 5);
    let pop = DifferentialEvolution::default().population_for(3) as u64;
    assert_eq!(r.evaluations, 6 * pop);
    assert_eq!(seen, vec![(2, 3 * pop), (4, 5 * pop)]);
    // An observer can stop the run.
    let r = Executor::new(&p, DifferentialEvolution::default())
        .observe(1, |pr: &Progress<'_>| {
            if pr.iteration >= 3 {
                Control::Stop
            } else {
                Control::Continue
            }
        })
        .run()
        .unwrap();
    assert_eq!(
        (r.termination, r.iterations),
        (Termination::StoppedByObserver, 3)
    );
    // Evaluation budget.
    let r = Executor::new(&p, DifferentialEvolution::default())
        .budget(Budget::evaluations(100))
        .run()
        .unwrap();
    assert_eq!(r.termination, Termination::MaxEvaluations);
    assert!(r.evaluations >= 100 && r.evaluations < 100 + pop);
    // Start outside the bounds is refused.
    let e = Executor::new(&p, NelderMead::default())
        .start(vec![0.0, 3.0, 0.0])
        .run()
        .unwrap_err();
    assert!(matches!(e, IdentError::OutOfBounds { .. }));
}

#[test]
fn latin_hypercube_stratifies_each_axis() {
    let b = Bounds::new(&[("a", 0.0, 1.0), ("b", -1.0, 1.0)]).unwrap();
    let mut rng = ispkit_data::seed::rng(1);
    let pts = latin_hypercube(&b, 10, &mut rng);
    for j in 0..2 {
        let mut cells: Vec<usize> = pts
            .iter()
            .map(|p| (((p[j] - b.lower()[j]) / b.width(j)) * 10.0).floor() as usize)
            .collect();
        cells.sort_unstable();
        assert_eq!(cells, (0..10).collect::<Vec<_>>());
    }
}

#[test]
fn the_first_generation_is_the_seeded_hypercube_with_the_start_first() {
    let p = Rosenbrock::new(3);
    let start = [1.0, 1.0, 1.0];
    let (g, best) = initial_population(&p, 8, 5, Some(&start));
    // The same draw as the hypercube alone, but for the first member.
    let lh = latin_hypercube(p.bounds(), 8, &mut ispkit_data::seed::rng(5));
    assert_eq!(g.pop[0], start);
    assert_eq!(g.pop[1..], lh[1..]);
    for (x, c) in g.pop.iter().zip(&g.costs) {
        assert_eq!(c.to_bits(), p.cost(x).to_bits());
    }
    // Rosenbrock's minimum, 0 at (1, 1, 1): the start is the best.
    assert_eq!(best.x, start);
    assert_eq!(best.cost.to_bits(), 0.0f64.to_bits());
    // Without a start, the best is the hypercube's own minimum.
    let (h, best) = initial_population(&p, 8, 5, None);
    assert_eq!(h.pop, lh);
    let i = argmin(&h.costs);
    assert_eq!(best.x, lh[i]);
}
