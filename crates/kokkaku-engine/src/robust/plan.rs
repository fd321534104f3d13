//! Exact search over body plans.
//!
//! Input: `n` sensors and two symmetric cost matrices: `joint[i][j]`, the cost of `i` and `j`
//! sharing a joint, and `skip[i][j]`, the cost of a missing segment between them (a bone of
//! constant length). Output: the few cheapest plans, cheapest first, each a complete
//! assignment of hips, chest, head and four limb chains (two from the chest, two from the
//! hips), with `15 − n` chains of one middle sensor.
//!
//! A plan's cost is the sum of its edges: hips–chest, chest–head, and per chain hub–proximal,
//! proximal–middle, middle–end (joint edges), where a one-middle chain has one skip edge,
//! before the middle sensor (it is the forearm or shin) or after it (upper arm or thigh).
//! Branch and bound: a partial plan's bound adds, for every sensor not yet placed, its
//! cheapest possible parent edge (every sensor but the hips has exactly one). Chains of a pair
//! are unordered (a canonical order by end sensor), so no plan is found twice, and the search
//! is independent of sensor order up to exact cost ties.

use kokkaku_model::Limb;

/// One limb chain of a plan: sensors from the hub outwards, the last one the hand or foot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Chain {
    pub(crate) limb: Limb,
    /// Sensors from proximal to distal.
    pub(crate) sensors: Vec<usize>,
    /// Place along the limb (0 proximal, 1 middle, 2 end) of each sensor.
    pub(crate) places: Vec<usize>,
}

/// A complete body plan.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Plan {
    pub(crate) cost: f64,
    pub(crate) hips: usize,
    pub(crate) chest: usize,
    pub(crate) head: usize,
    /// Two arms, then two legs.
    pub(crate) chains: Vec<Chain>,
}

impl Plan {
    /// A role key per sensor, independent of left and right: (kind, place, end sensor).
    pub(crate) fn roles(&self, n: usize) -> Vec<(u8, usize, usize)> {
        let mut r = vec![(255, 0, usize::MAX); n];
        r[self.hips] = (0, 0, 0);
        r[self.chest] = (1, 0, 0);
        r[self.head] = (2, 0, 0);
        for c in &self.chains {
            let kind = if c.limb == Limb::Arm { 3 } else { 4 };
            let end = *c.sensors.last().unwrap_or(&0);
            for (s, p) in c.sensors.iter().zip(&c.places) {
                r[*s] = (kind, *p, end);
            }
        }
        r
    }

    /// The plan's edges as sensor pairs (parent, child).
    pub(crate) fn edges(&self) -> Vec<(usize, usize)> {
        let mut e = vec![(self.hips, self.chest), (self.chest, self.head)];
        for c in &self.chains {
            let hub = if c.limb == Limb::Arm { self.chest } else { self.hips };
            let mut prev = hub;
            for &s in &c.sensors {
                e.push((prev, s));
                prev = s;
            }
        }
        e
    }
}

/// A chain candidate during the search.
#[derive(Clone, Copy)]
struct Cand {
    /// Cost of the chain's edges less its sensors' cheapest parent edges.
    excess: f64,
    /// Up to three sensors; `len` of them used.
    s: [usize; 3],
    places: [usize; 3],
    len: usize,
}

struct Search<'a> {
    n: usize,
    joint: &'a [f64],
    skip: &'a [f64],
    /// Cheapest parent edge per sensor (bound).
    min_in: Vec<f64>,
    /// One-middle chains the plan must hold.
    short: usize,
    keep: usize,
    best: Vec<Plan>,
    nodes: u64,
    budget: u64,
    /// A cutoff set from outside (iterative widening), on top of the kept plans' own.
    limit: f64,
}

impl Search<'_> {
    fn j(&self, a: usize, b: usize) -> f64 {
        self.joint[a * self.n + b]
    }

    fn k(&self, a: usize, b: usize) -> f64 {
        self.skip[a * self.n + b]
    }

    /// The cost above which a plan cannot enter the kept list.
    fn cutoff(&self) -> f64 {
        if self.best.len() < self.keep {
            self.limit
        } else {
            self.best[self.keep - 1].cost.min(self.limit)
        }
    }

    fn bound(&self, used: u32) -> f64 {
        (0..self.n)
            .filter(|&v| used & (1 << v) == 0)
            .map(|v| self.min_in[v])
            .sum()
    }

    fn offer(&mut self, plan: Plan) {
        let pos = self
            .best
            .iter()
            .position(|p| plan.cost < p.cost)
            .unwrap_or(self.best.len());
        self.best.insert(pos, plan);
        self.best.truncate(self.keep);
    }

    /// Chain candidates from `hub` among the unused sensors, cheapest first, whose excess over
    /// their sensors' cheapest parent edges stays below `slack` (others cannot beat the
    /// cutoff), with the end sensor greater than `min_end`.
    fn chains(
        &self,
        hub: usize,
        used: u32,
        kinds: (bool, bool),
        min_end: Option<usize>,
        slack: f64,
    ) -> Vec<Cand> {
        let (allow_long, allow_short) = kinds;
        let free: Vec<usize> = (0..self.n).filter(|&v| used & (1 << v) == 0).collect();
        let mut out = Vec::new();
        let end_ok = |e: usize| min_end.is_none_or(|m| e > m);
        let ex = |cost: f64, v: usize| cost - self.min_in[v];
        for &u in &free {
            let xu_joint = ex(self.j(hub, u), u);
            let xu_skip = ex(self.k(hub, u), u);
            if xu_joint.min(xu_skip) >= slack {
                continue;
            }
            for &w in &free {
                if w == u {
                    continue;
                }
                if allow_short && end_ok(w) {
                    // u proximal with the middle missing after it, or u the middle with the
                    // proximal missing; both readings are plans (the second for margins).
                    let prox = xu_joint + ex(self.k(u, w), w);
                    let mid = xu_skip + ex(self.j(u, w), w);
                    for (excess, place) in [(prox, 0), (mid, 1)] {
                        if excess < slack {
                            out.push(Cand {
                                excess,
                                s: [u, w, 0],
                                places: [place, 2, 0],
                                len: 2,
                            });
                        }
                    }
                }
                if allow_long {
                    let base = xu_joint + ex(self.j(u, w), w);
                    if base >= slack {
                        continue;
                    }
                    for &x in &free {
                        if x != u && x != w && end_ok(x) {
                            let excess = base + ex(self.j(w, x), x);
                            if excess < slack {
                                out.push(Cand {
                                    excess,
                                    s: [u, w, x],
                                    places: [0, 1, 2],
                                    len: 3,
                                });
                            }
                        }
                    }
                }
            }
        }
        out.sort_by(|a, b| a.excess.total_cmp(&b.excess).then(a.s.cmp(&b.s)));
        out
    }

    fn run(&mut self) {
        let n = self.n;
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for h in 0..n {
            for c in 0..n {
                if h != c {
                    pairs.push((self.j(h, c), h, c));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (hc, h, c) in pairs {
            let used = (1u32 << h) | (1 << c);
            // Neither hips nor chest needs a parent edge of its own beyond hips–chest.
            if hc + self.bound(used) >= self.cutoff() {
                continue;
            }
            let mut heads: Vec<(f64, usize)> = (0..n)
                .filter(|&e| used & (1 << e) == 0)
                .map(|e| (self.j(c, e), e))
                .collect();
            heads.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (ce, e) in heads {
                let used = used | (1 << e);
                let cost = hc + ce;
                if cost + self.bound(used) >= self.cutoff() {
                    continue;
                }
                self.limbs(h, c, e, used, cost, &mut Vec::new());
                if self.nodes > self.budget {
                    return;
                }
            }
        }
    }

    /// Places the remaining chains: arms (from the chest) first, then legs (from the hips).
    fn limbs(&mut self, h: usize, c: usize, e: usize, used: u32, cost: f64, chains: &mut Vec<(Limb, Cand)>) {
        self.nodes += 1;
        if self.nodes > self.budget {
            return;
        }
        let placed = chains.len();
        if placed == 4 {
            if used.count_ones() as usize == self.n {
                let plan = Plan {
                    cost,
                    hips: h,
                    chest: c,
                    head: e,
                    chains: chains
                        .iter()
                        .map(|(limb, k)| Chain {
                            limb: *limb,
                            sensors: k.s[..k.len].to_vec(),
                            places: k.places[..k.len].to_vec(),
                        })
                        .collect(),
                };
                self.offer(plan);
            }
            return;
        }
        let (limb, hub) = if placed < 2 { (Limb::Arm, c) } else { (Limb::Leg, h) };
        let shorts_used = chains.iter().filter(|(_, k)| k.len == 2).count();
        let shorts_left = self.short - shorts_used;
        let chains_left = 4 - placed;
        let allow_short = shorts_left > 0;
        let allow_long = shorts_left < chains_left;
        // The second chain of a pair has a larger end sensor than the first.
        let min_end = if placed % 2 == 1 {
            chains.last().map(|(_, k)| k.s[k.len - 1])
        } else {
            None
        };
        let bound = self.bound(used);
        let slack = self.cutoff() - cost - bound;
        for cand in self.chains(hub, used, (allow_long, allow_short), min_end, slack) {
            let mut u = used;
            let mut chain_cost = cand.excess;
            for &s in &cand.s[..cand.len] {
                u |= 1 << s;
                chain_cost += self.min_in[s];
            }
            let ncost = cost + chain_cost;
            if cost + bound + cand.excess >= self.cutoff() {
                // Sorted by excess: nothing later can beat the cutoff either.
                break;
            }
            chains.push((limb, cand));
            self.limbs(h, c, e, u, ncost, chains);
            chains.pop();
            if self.nodes > self.budget {
                return;
            }
        }
    }
}

/// The result of a plan search.
pub(crate) struct PlanSearch {
    /// Cheapest first.
    pub(crate) plans: Vec<Plan>,
    /// `false` if the node budget ran out (the best found may not be the best).
    pub(crate) exhaustive: bool,
}

/// Searches all body plans of `n` sensors (11 to 15) and returns the `keep` cheapest.
pub(crate) fn search(n: usize, joint: &[f64], skip: &[f64], keep: usize) -> PlanSearch {
    debug_assert!((11..=15).contains(&n));
    let min_in = (0..n)
        .map(|v| {
            (0..n)
                .filter(|&u| u != v)
                .map(|u| joint[u * n + v].min(if n < 15 { skip[u * n + v] } else { f64::INFINITY }))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let mut s = Search {
        n,
        joint,
        skip,
        min_in,
        short: 15 - n,
        keep: keep.max(1),
        best: Vec::new(),
        nodes: 0,
        budget: 400_000,
        limit: f64::INFINITY,
    };
    // Iterative widening: search under a cutoff just above the lower bound of any plan, and
    // widen it until enough plans are found. Each pass prunes hard; the first plans a wide
    // search finds are poor and would let almost everything through.
    let sum: f64 = s.min_in.iter().sum();
    let top = s.min_in.iter().copied().fold(0.0, f64::max);
    let lb = (sum - top).max(1e-300);
    for widen in [0.05, 0.2, 0.5, 1.0, 2.0, 5.0, f64::INFINITY] {
        s.best.clear();
        s.nodes = 0;
        s.limit = lb * (1.0 + widen);
        s.run();
        if s.best.len() >= s.keep || s.nodes > s.budget {
            break;
        }
    }
    PlanSearch {
        exhaustive: s.nodes <= s.budget,
        plans: s.best,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::Part;

    /// Costs from a true plan: 0.01 on true joint edges, 1 elsewhere; skip edges 0.02 where
    /// a missing segment lies between, 1 elsewhere.
    fn costs(parts: &[Part]) -> (Vec<f64>, Vec<f64>) {
        let n = parts.len();
        let present = |p: Part| parts.contains(&p);
        let mut j = vec![1.0; n * n];
        let mut k = vec![1.0; n * n];
        for (a, &pa) in parts.iter().enumerate() {
            for (b, &pb) in parts.iter().enumerate() {
                if pb.parent_among(present) == Some(pa) || pa.parent_among(present) == Some(pb) {
                    let direct = pb.full_parent() == Some(pa) || pa.full_parent() == Some(pb);
                    if direct {
                        j[a * n + b] = 0.01;
                    } else {
                        k[a * n + b] = 0.02;
                    }
                }
            }
        }
        (j, k)
    }

    fn check(parts: &[Part]) {
        let n = parts.len();
        let (j, k) = costs(parts);
        let r = search(n, &j, &k, 3);
        assert!(r.exhaustive);
        let best = &r.plans[0];
        assert_eq!(parts[best.hips], Part::Hips);
        assert_eq!(parts[best.chest], Part::Chest);
        assert_eq!(parts[best.head], Part::Head);
        for c in &best.chains {
            for (s, p) in c.sensors.iter().zip(&c.places) {
                assert_eq!(parts[*s].limb(), Some((c.limb, *p)), "{:?}", parts[*s]);
            }
        }
        assert!(r.plans.len() > 1 && r.plans[1].cost > best.cost);
    }

    #[test]
    fn fifteen_sensors_in_any_order() {
        let mut parts = Part::ALL.to_vec();
        check(&parts);
        parts.reverse();
        check(&parts);
        parts.rotate_left(4);
        check(&parts);
    }

    #[test]
    fn missing_segments_take_skip_edges() {
        let parts: Vec<Part> = Part::ALL
            .into_iter()
            .filter(|p| !matches!(p, Part::LeftForearm | Part::RightUpperArm | Part::LeftShin | Part::RightThigh))
            .collect();
        check(&parts);
    }
}
