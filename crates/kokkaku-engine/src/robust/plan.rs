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

/// A sensor's role in a plan, left and right aside: (kind, place, end sensor of its chain).
pub(crate) type Role = (u8, usize, usize);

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
    pub(crate) fn roles(&self, n: usize) -> Vec<Role> {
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
            let hub = if c.limb == Limb::Arm {
                self.chest
            } else {
                self.hips
            };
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
    /// The sensors as a bit set.
    mask: u32,
    /// Sensor indices (below 16), small so that the search scans few cache lines.
    s: [u8; 3],
    places: [u8; 3],
    len: u8,
}

impl Cand {
    /// Sensors, then length, then places, packed so that integer order is their
    /// lexicographic order (sensor indices are below 16, places below 4).
    fn tiebreak(&self) -> u32 {
        let [s0, s1, s2] = self.s.map(u32::from);
        let [p0, p1, p2] = self.places.map(u32::from);
        (s0 << 8 | s1 << 4 | s2) << 16 | u32::from(self.len) << 8 | (p0 << 4 | p1 << 2 | p2)
    }

    /// The sensors, proximal first.
    fn sensors(&self) -> impl Iterator<Item = usize> + '_ {
        self.s[..usize::from(self.len)]
            .iter()
            .map(|&v| usize::from(v))
    }

    /// The last sensor (hand or foot).
    fn end(&self) -> usize {
        usize::from(self.s[usize::from(self.len) - 1])
    }
}

/// An integer whose order is `f64::total_cmp`'s order of `x`.
fn total_key(x: f64) -> i64 {
    let b = x.to_bits().cast_signed();
    b ^ ((b >> 63).cast_unsigned() >> 1).cast_signed()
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
    /// The smallest value a cutoff test of this pass pruned at.
    pruned_min: f64,
    /// Per sensor, the parents it may have (bit sets): its cheapest few by joint cost, and by
    /// skip cost. The true parent is almost always among them; the rest cannot make a
    /// competitive plan and only slow the search.
    allow_j: Vec<u32>,
    allow_k: Vec<u32>,
    /// Sensors that may not be the head.
    forbid_head: u32,
    /// Chain candidates per hub, built on first use.
    cands: Vec<Option<std::rc::Rc<Vec<Cand>>>>,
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

    /// The cheapest parent edges of the sensors not in `used`, summed in sensor order.
    /// `true` (prune) where `x` is at or above the cutoff; keeps the smallest such `x`.
    fn prune(&mut self, x: f64) -> bool {
        let pruned = x >= self.cutoff();
        if pruned && x < self.pruned_min {
            self.pruned_min = x;
        }
        pruned
    }

    fn bound(&self, used: u32) -> f64 {
        // The unused sensors' bits, lowest first: the same sum as filtering `0..n` (and as
        // `Iterator::sum`, which starts from -0.0), without a branch per sensor, the
        // running sum in a register.
        let mut rest = !used & ((1u32 << self.n) - 1);
        let mut sum = -0.0;
        while rest != 0 {
            sum += self.min_in[rest.trailing_zeros() as usize];
            rest &= rest - 1;
        }
        sum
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

    /// Every chain candidate from `hub`, sorted by excess (cost over its sensors' cheapest
    /// parent edges), built once per hub and filtered during the search.
    fn candidates(&mut self, hub: usize) -> std::rc::Rc<Vec<Cand>> {
        if let Some(c) = &self.cands[hub] {
            return c.clone();
        }
        let n = self.n;
        let mut out = Vec::new();
        let ex = |cost: f64, v: usize| cost - self.min_in[v];
        let short = self.short > 0;
        let (aj, ak) = (&self.allow_j, &self.allow_k);
        let pj = |p: usize, c: usize| aj[c] & (1 << p) != 0;
        let pk = |p: usize, c: usize| ak[c] & (1 << p) != 0;
        for u in (0..n).filter(|&u| u != hub && (pj(hub, u) || pk(hub, u))) {
            let xu_joint = ex(self.j(hub, u), u);
            let xu_skip = ex(self.k(hub, u), u);
            for w in (0..n).filter(|&w| w != hub && w != u && (pj(u, w) || pk(u, w))) {
                if short && (pj(hub, u) && pk(u, w) || pk(hub, u) && pj(u, w)) {
                    // u proximal with the middle missing after it, or u the middle with the
                    // proximal missing; both readings are plans (the second for margins).
                    let prox = xu_joint + ex(self.k(u, w), w);
                    let mid = xu_skip + ex(self.j(u, w), w);
                    for (excess, place) in [(prox, 0), (mid, 1)] {
                        out.push(Cand {
                            excess,
                            mask: (1 << u) | (1 << w),
                            s: [u as u8, w as u8, 0],
                            places: [place, 2, 0],
                            len: 2,
                        });
                    }
                }
                if self.short < 4 && pj(hub, u) && pj(u, w) {
                    let base = xu_joint + ex(self.j(u, w), w);
                    for x in (0..n).filter(|&x| x != hub && x != u && x != w && pj(w, x)) {
                        out.push(Cand {
                            excess: base + ex(self.j(w, x), x),
                            mask: (1 << u) | (1 << w) | (1 << x),
                            s: [u as u8, w as u8, x as u8],
                            places: [0, 1, 2],
                            len: 3,
                        });
                    }
                }
            }
        }
        // By excess, then sensors; candidates alike in both keep the order they were made in
        // (two-sensor readings before the three-sensor chain, the proximal reading first):
        // with that as the last key no two candidates compare equal, so an unstable sort
        // gives the one order a stable sort would.
        // The keys are made once and sorted as integers, the position as the lowest bits.
        let mut keys: Vec<u128> = out
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let excess = total_key(c.excess).cast_unsigned() ^ (1 << 63);
                u128::from(excess) << 64 | u128::from(c.tiebreak()) << 32 | i as u128
            })
            .collect();
        keys.sort_unstable();
        let out: Vec<Cand> = keys.iter().map(|&k| out[k as u32 as usize]).collect();
        let rc = std::rc::Rc::new(out);
        self.cands[hub] = Some(rc.clone());
        rc
    }

    fn run(&mut self) {
        let n = self.n;
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for h in 0..n {
            for c in 0..n {
                if h != c && self.allow_j[c] & (1 << h) != 0 {
                    pairs.push((self.j(h, c), h, c));
                }
            }
        }
        // Made in (hips, chest) order: that order breaks cost ties, as a stable sort would.
        pairs.sort_unstable_by_key(|&(cost, h, c)| (total_key(cost), h, c));
        for (hc, h, c) in pairs {
            let used = (1u32 << h) | (1 << c);
            // Neither hips nor chest needs a parent edge of its own beyond hips–chest.
            if self.prune(hc + self.bound(used)) {
                continue;
            }
            let mut heads: Vec<(f64, usize)> = (0..n)
                .filter(|&e| {
                    used & (1 << e) == 0
                        && self.allow_j[e] & (1 << c) != 0
                        && self.forbid_head & (1 << e) == 0
                })
                .map(|e| (self.j(c, e), e))
                .collect();
            heads.sort_unstable_by_key(|&(cost, e)| (total_key(cost), e));
            for (ce, e) in heads {
                let used = used | (1 << e);
                let cost = hc + ce;
                if self.prune(cost + self.bound(used)) {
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
    fn limbs(
        &mut self,
        h: usize,
        c: usize,
        e: usize,
        used: u32,
        cost: f64,
        chains: &mut Vec<(Limb, Cand)>,
    ) {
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
                            sensors: k.sensors().collect(),
                            places: k.places[..usize::from(k.len)]
                                .iter()
                                .map(|&p| usize::from(p))
                                .collect(),
                        })
                        .collect(),
                };
                self.offer(plan);
            }
            return;
        }
        let (limb, hub) = if placed < 2 {
            (Limb::Arm, c)
        } else {
            (Limb::Leg, h)
        };
        let shorts_used = chains.iter().filter(|(_, k)| k.len == 2).count();
        let shorts_left = self.short - shorts_used;
        let chains_left = 4 - placed;
        let allow_short = shorts_left > 0;
        let allow_long = shorts_left < chains_left;
        // The second chain of a pair has a larger end sensor than the first.
        let min_end = if placed % 2 == 1 {
            chains.last().map(|(_, k)| k.end())
        } else {
            None
        };
        let bound = self.bound(used);
        let cands = self.candidates(hub);
        for cand in cands.iter() {
            if self.prune(cost + bound + cand.excess) {
                // Sorted by excess: nothing later can beat the cutoff either.
                break;
            }
            let long = cand.len == 3;
            if cand.mask & used != 0
                || (long && !allow_long)
                || (!long && !allow_short)
                || min_end.is_some_and(|m| cand.end() <= m)
            {
                continue;
            }
            let u = used | cand.mask;
            let chain_cost = cand.excess + cand.sensors().map(|s| self.min_in[s]).sum::<f64>();
            let ncost = cost + chain_cost;
            chains.push((limb, *cand));
            self.limbs(h, c, e, u, ncost, chains);
            chains.pop();
            if self.nodes > self.budget {
                return;
            }
        }
    }
}

/// Parents considered per sensor.
pub(crate) const PARENTS: usize = 7;

/// Per sensor, the parents it may have under `cost` as a bit set: the `m` cheapest, and any
/// within 2.5 times the cheapest.
pub(crate) fn allowed(n: usize, cost: &[f64], m: usize) -> Vec<u32> {
    (0..n)
        .map(|v| {
            let mut p: Vec<usize> = (0..n).filter(|&u| u != v).collect();
            // The index makes the key total: no two compare equal, so unstable is stable.
            p.sort_unstable_by(|&a, &b| {
                cost[a * n + v].total_cmp(&cost[b * n + v]).then(a.cmp(&b))
            });
            let cheapest = p.first().map_or(f64::INFINITY, |&u| cost[u * n + v]);
            // The few cheapest, and any nearly as cheap: a sensor rigid with many others
            // (a chest with folded arms) has many cheap parents besides its true one.
            p.iter()
                .enumerate()
                .filter(|&(rank, &u)| rank < m || cost[u * n + v] <= 2.5 * cheapest)
                .fold(0u32, |acc, (_, &u)| acc | (1 << u))
        })
        .collect()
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
    search_without_heads(n, joint, skip, keep, 0)
}

/// [`search`] among plans whose head is none of the sensors in the bit set `forbid_head`.
pub(crate) fn search_without_heads(
    n: usize,
    joint: &[f64],
    skip: &[f64],
    keep: usize,
    forbid_head: u32,
) -> PlanSearch {
    debug_assert!((11..=15).contains(&n));
    let min_in = (0..n)
        .map(|v| {
            (0..n)
                .filter(|&u| u != v)
                .map(|u| {
                    joint[u * n + v].min(if n < 15 {
                        skip[u * n + v]
                    } else {
                        f64::INFINITY
                    })
                })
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
        budget: 3_000_000,
        limit: f64::INFINITY,
        pruned_min: f64::INFINITY,
        cands: vec![None; n],
        forbid_head,
        allow_j: allowed(n, joint, PARENTS),
        allow_k: if n < 15 {
            allowed(n, skip, PARENTS)
        } else {
            vec![0; n]
        },
    };
    // Iterative widening: search under a cutoff just above the lower bound of any plan, and
    // widen it until enough plans are found. Each pass prunes hard; the first plans a wide
    // search finds are poor and would let almost everything through.
    let sum: f64 = s.min_in.iter().sum();
    let top = s.min_in.iter().copied().fold(0.0, f64::max);
    let lb = (sum - top).max(1e-300);
    // A pass followed by another stopped short of `keep` plans, so its list was never full
    // and its cutoff was its limit throughout: a wider limit no larger than every value that
    // pass pruned at takes the very same steps, and is skipped.
    let mut ran = false;
    for widen in [0.05, 0.2, 0.5, 1.0, 2.0, 5.0, f64::INFINITY] {
        let limit = lb * (1.0 + widen);
        if ran && limit <= s.pruned_min {
            continue;
        }
        ran = true;
        s.best.clear();
        s.nodes = 0;
        s.pruned_min = f64::INFINITY;
        s.limit = limit;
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
            .filter(|p| {
                !matches!(
                    p,
                    Part::LeftForearm | Part::RightUpperArm | Part::LeftShin | Part::RightThigh
                )
            })
            .collect();
        check(&parts);
    }
}
