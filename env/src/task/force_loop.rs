//! The force loop: the strike speed that brings a strike's figure (the peak force, or the
//! impulse) to a target, found from the controller's own strikes with the pulse held fixed.
//!
//! The first strike is at a start speed; after a strike that hit, the next speed is a secant
//! step on the last two hits (the first step scales the speed by target / figure: the figure
//! scales about linearly with the speed at impact), kept within a factor 1.5 of the present
//! speed and, if [`ForceLoopParams::speed_range`] is set, inside it; a strike that missed (no
//! contact, or a strike that failed) moves the speed by [`Miss`]. The loop ends when a figure is
//! within [`ForceLoopParams::tolerance`] of the target or after
//! [`ForceLoopParams::max_strikes`] strikes; the strike nearest the target is the result.
//!
//! The loop is sans-I/O: [`ForceLoop::speed`] says where to strike next, [`ForceLoop::observe`]
//! takes the figure struck there. `hammer tune`'s draws ([`ForceLoopParams::TUNE`]) and the
//! robot's force loop of `hammer_gym`'s pulse environments ([`ForceLoopParams::robot`], through
//! the bindings' `ForceLoop`, which strikes N targets together) run this one rule.

/// What the loop does after a strike that missed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Miss {
    /// The speed times this factor, then bounded as a hit's step is.
    Scale(f64),
    /// Halfway back to the last speed that hit (to the start speed before any hit), unbounded.
    HalveBack,
}

/// The constants of a force loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceLoopParams {
    /// The most strikes spent on one target.
    pub max_strikes: usize,
    /// The relative error of the figure at which the loop stops (e.g. 0.005: 0.5 %).
    pub tolerance: f64,
    /// The step after a miss.
    pub miss: Miss,
    /// The speeds a step may reach (m/s), or `None`: unbounded but for the factor 1.5.
    pub speed_range: Option<[f64; 2]>,
}

impl ForceLoopParams {
    /// `hammer tune`'s draws ([`crate::task`]'s distribution in `hammer_optimize::draws`): at
    /// most 5 strikes to within 0.5 %, a miss halved back towards the last hit's speed.
    pub const TUNE: Self = Self {
        max_strikes: 5,
        tolerance: 0.005,
        miss: Miss::HalveBack,
        speed_range: None,
    };

    /// The most strikes of the robot's force loop of the pulse environments.
    pub const ROBOT_STRIKES: usize = 4;

    /// The robot's force loop of `hammer_gym`'s pulse environments: at most `max_strikes`
    /// (default [`Self::ROBOT_STRIKES`]) to within `tolerance`, a miss struck again 25 % faster,
    /// the speeds in [0.05, 2] m/s.
    pub fn robot(tolerance: f64, max_strikes: usize) -> Self {
        Self {
            max_strikes,
            tolerance,
            miss: Miss::Scale(1.25),
            speed_range: Some([0.05, 2.0]),
        }
    }
}

/// One target's force loop (module docs): the state between strikes.
#[derive(Clone, Debug)]
pub struct ForceLoop {
    params: ForceLoopParams,
    target: f64,
    start: f64,
    speed: f64,
    /// The last hit's (speed, figure).
    last: Option<(f64, f64)>,
    /// The strike nearest the target so far: (index, relative error).
    best: Option<(usize, f64)>,
    strikes: usize,
    within: bool,
}

impl ForceLoop {
    /// A loop towards `target` (N or N s, > 0) whose first strike is at `start_speed` (m/s).
    pub fn new(params: ForceLoopParams, start_speed: f64, target: f64) -> Self {
        Self {
            params,
            target,
            start: start_speed,
            speed: start_speed,
            last: None,
            best: None,
            strikes: 0,
            within: false,
        }
    }

    /// The speed of the next strike (m/s); once the figure is within the tolerance, the speed
    /// of that strike.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Whether the loop ended: a figure within the tolerance, or the strikes spent.
    pub fn done(&self) -> bool {
        self.within || self.strikes >= self.params.max_strikes
    }

    /// The strikes spent.
    pub fn strikes(&self) -> usize {
        self.strikes
    }

    /// The index of the strike nearest the target, `None` if none hit.
    pub fn chosen(&self) -> Option<usize> {
        self.best.map(|(k, _)| k)
    }

    /// Takes the figure of the strike at [`Self::speed`] (not `> 0`, e.g. 0 or NaN: a miss) and
    /// moves the speed. Ignored once [`Self::done`].
    pub fn observe(&mut self, figure: f64) {
        if self.done() {
            return;
        }
        let k = self.strikes;
        self.strikes += 1;
        let speed = self.speed;
        let hit = figure > 0.0; // false for NaN
        if !hit {
            self.speed = match self.params.miss {
                Miss::Scale(factor) => self.bounded(speed * factor, speed),
                Miss::HalveBack => match self.last {
                    Some((v, _)) => 0.5 * (speed + v),
                    None => 0.5 * (speed + self.start),
                },
            };
            return;
        }
        let want = self.target;
        let err = (figure / want - 1.0).abs();
        if self.best.is_none_or(|(_, e)| err < e) {
            self.best = Some((k, err));
        }
        if err <= self.params.tolerance {
            self.within = true;
            return;
        }
        let next = match self.last {
            // Secant on figure(speed).
            Some((v0, f0)) if (figure - f0).abs() > 1e-9 * want => {
                speed + (want - figure) * (speed - v0) / (figure - f0)
            }
            _ => speed * want / figure,
        };
        self.last = Some((speed, figure));
        self.speed = self.bounded(next, speed);
    }

    /// `next` within a factor 1.5 of `speed`, then inside the speed range.
    fn bounded(&self, next: f64, speed: f64) -> f64 {
        let v = next.clamp(speed / 1.5, speed * 1.5);
        match self.params.speed_range {
            Some([lo, hi]) => v.clamp(lo, hi),
            None => v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The speeds struck by a loop on the figure `f(v)` until it is done.
    fn run(p: ForceLoopParams, start: f64, target: f64, f: impl Fn(f64) -> f64) -> Vec<f64> {
        let mut l = ForceLoop::new(p, start, target);
        let mut struck = Vec::new();
        while !l.done() {
            struck.push(l.speed());
            l.observe(f(l.speed()));
        }
        struck
    }

    #[test]
    fn a_linear_figure_is_met_by_the_first_step() {
        // figure = 2000 v: the scaled first step lands on the target exactly.
        let p = ForceLoopParams::robot(0.005, 4);
        let mut l = ForceLoop::new(p, 0.5, 1200.0);
        l.observe(1000.0);
        assert_eq!(l.speed(), 0.6);
        l.observe(1200.0);
        assert!(l.done());
        assert_eq!((l.chosen(), l.strikes()), (Some(1), 2));
    }

    #[test]
    fn the_secant_finds_an_affine_figure_on_its_second_step() {
        // figure = 3000 v - 300: the scaled step misses, the secant on two hits is exact.
        let f = |v: f64| 3000.0 * v - 300.0;
        let struck = run(ForceLoopParams::TUNE, 0.4, 1200.0, f);
        assert_eq!(struck.len(), 3);
        assert!((f(struck[2]) / 1200.0 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn steps_stay_within_a_factor_and_the_range() {
        // A figure far below the target: every step is the factor 1.5, capped at 2 m/s.
        let struck = run(ForceLoopParams::robot(0.005, 4), 0.5, 1e6, |v| v);
        assert_eq!(struck, vec![0.5, 0.75, 1.125, 1.6875]);
        let struck = run(ForceLoopParams::robot(0.005, 4), 1.5, 1e6, |v| v);
        assert_eq!(struck, vec![1.5, 2.0, 2.0, 2.0]);
    }

    #[test]
    fn misses_scale_or_halve_back() {
        let miss = |_: f64| 0.0;
        let robot = run(ForceLoopParams::robot(0.005, 4), 0.5, 1000.0, miss);
        assert_eq!(robot, vec![0.5, 0.625, 0.78125, 0.9765625]);
        // Halved back towards the start before any hit: the start speed again.
        let tune = run(ForceLoopParams::TUNE, 0.5, 1000.0, miss);
        assert_eq!(tune, vec![0.5; 5]);
        let mut l = ForceLoop::new(ForceLoopParams::TUNE, 0.5, 1000.0);
        l.observe(500.0); // a hit at 0.5: the next speed 0.75 (the factor 1.5)
        assert_eq!(l.speed(), 0.75);
        l.observe(f64::NAN); // a failed strike: halfway back to 0.5
        assert_eq!(l.speed(), 0.625);
        assert_eq!(l.chosen(), Some(0));
    }

    #[test]
    fn the_nearest_strike_is_chosen_and_a_done_loop_ignores_more() {
        let mut l = ForceLoop::new(ForceLoopParams::robot(0.005, 2), 0.5, 1000.0);
        l.observe(900.0);
        l.observe(1300.0);
        assert!(l.done());
        assert_eq!(l.chosen(), Some(0));
        l.observe(1000.0);
        assert_eq!((l.chosen(), l.strikes()), (Some(0), 2));
    }
}
