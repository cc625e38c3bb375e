//! Print, for each scanned hit time of a built-in scenario, how many sampled contact
//! candidates stop at each constraint, and the best energy there.
//!
//! `cargo run --release -p batting --example scan -- paper-ellipse`

use batting::planner::{HitTime, Stage};
use batting::scenario::Scenario;

fn main() {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "paper-ellipse".into());
    let scenario = match Scenario::builtin(&name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let problem = &scenario.problem;
    print!("{:>7}", "hit");
    for s in Stage::ALL {
        print!(" {:>8}", &s.key()[..s.key().len().min(8)]);
    }
    println!(" {:>10} {:>10}", "energy", "theta1");
    for h in problem.hit_times(scenario.throw_time) {
        let ctx = HitTime::new(problem, &scenario.throw, scenario.throw_time, h);
        if !ctx.in_reach() {
            continue;
        }
        let (best, counts) = ctx.optimize();
        print!("{h:>7.3}");
        for c in counts.counts {
            print!(" {c:>8}");
        }
        match best.and_then(|b| b.optimum.map(|o| (o.1, b.pose.theta[0]))) {
            Some((e, t)) => println!(" {e:>10.4} {t:>10.4}"),
            None => println!(),
        }
    }
}
