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
//!
//! The cutoff starts just above the lowest bound and widens until enough plans are found;
//! each wider pass resumes only the nodes the last one pruned (in depth-first order, so the
//! plans and their order are a single depth-first pass's). The legs are placed last, and
//! looked up by the sensors left rather than scanned: the second leg must hold exactly the
//! sensors left, the first must leave a second leg's, and the second arm must leave two
//! legs'. The plain search (every pass from the root, every candidate scanned) is kept for
//! the test that holds this one to it.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::rc::Rc;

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
    /// The hub a limb chain hangs from: the chest for an arm, the hips for a leg.
    pub(crate) fn hub_of(&self, limb: Limb) -> usize {
        if limb == Limb::Arm {
            self.chest
        } else {
            self.hips
        }
    }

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
    /// A placeholder where a hub has no candidates (never reached: a chain is placed only
    /// from its hub's list).
    const NONE: Cand = Cand {
        excess: 0.0,
        mask: 0,
        s: [0; 3],
        places: [2, 0, 0],
        len: 1,
    };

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
        usize::from(self.s[usize::from(self.len).max(1) - 1])
    }
}

/// An integer whose order is `f64::total_cmp`'s order of `x`.
fn total_key(x: f64) -> i64 {
    let b = x.to_bits().cast_signed();
    b ^ ((b >> 63).cast_unsigned() >> 1).cast_signed()
}

/// Bits of a candidate's position in the one-word sort keys of [`Search::candidates`]
/// (positions are `u16` throughout the search).
const POS_BITS: u32 = 16;
/// The position's bits of such a key.
const POS_MASK: u64 = (1 << POS_BITS) - 1;

/// `out` by excess, then [`Cand::tiebreak`], then position in `out` (see
/// [`Search::candidates`]): the order of the full keys excess, tiebreak, position.
fn in_order(out: &[Cand]) -> Vec<Cand> {
    // The keys are made once and sorted as integers, the position as the lowest bits.
    let full = |i: usize| {
        let c = &out[i];
        let excess = total_key(c.excess).cast_unsigned() ^ (1 << 63);
        u128::from(excess) << 64 | u128::from(c.tiebreak()) << 32 | i as u128
    };
    if out.len() <= 1 << POS_BITS {
        // One word a candidate, cheaper to sort than the full key: the excess key's high
        // bits over the position. That is the full key's order wherever the high bits
        // differ (they are its highest bits); the rare runs alike in them (excesses within
        // a few ulps, or equal) are then put in the full key's order, so the order is the
        // full key's throughout.
        let mut keys: Vec<u64> = (0..out.len())
            .map(|i| (full(i) >> 64) as u64 & !POS_MASK | i as u64)
            .collect();
        keys.sort_unstable();
        let mut a = 0;
        while a < keys.len() {
            let high = keys[a] & !POS_MASK;
            let b = a + keys[a..]
                .iter()
                .take_while(|&&k| k & !POS_MASK == high)
                .count();
            if b - a > 1 {
                keys[a..b].sort_unstable_by_key(|&k| full((k & POS_MASK) as usize));
            }
            a = b;
        }
        keys.iter().map(|&k| out[(k & POS_MASK) as usize]).collect()
    } else {
        let mut keys: Vec<u128> = (0..out.len()).map(full).collect();
        keys.sort_unstable();
        keys.iter().map(|&k| out[k as u32 as usize]).collect()
    }
}

/// The candidates of one hub, and an index of them by sensor set.
struct HubCands {
    /// By excess, then sensors (see [`Search::candidates`]).
    list: Vec<Cand>,
    n: usize,
    /// The candidates by sensor set, built the first time the hub is the hips (only legs are
    /// looked up by set).
    index: std::cell::OnceCell<MaskIndex>,
}

/// The candidates of a hub by sensor set.
struct MaskIndex {
    /// (sensor set, position in the list) packed as `set << 16 | position`, sorted: each
    /// set's candidates in list order.
    by_mask: Vec<u32>,
    /// Bit `m` set where some candidate has the sensor set `m`.
    has: Vec<u64>,
    /// Whether two candidates' disjoint sensor sets make up a set (both legs): bit `m` of
    /// the first half says whether set `m` was asked, of the second the answer.
    pairs: std::cell::RefCell<Vec<u64>>,
}

impl HubCands {
    fn index(&self) -> &MaskIndex {
        self.index.get_or_init(|| {
            // Sets are below 2^15 and positions below 2^16 (at most 15·14·13 + 2·15·14
            // candidates): one integer holds both, and two stable counting passes over the
            // set's bytes (positions come in ascending) sort by set, then position.
            let mut by_mask: Vec<u32> = self
                .list
                .iter()
                .enumerate()
                .map(|(i, c)| c.mask << 16 | i as u32)
                .collect();
            let mut spare = vec![0u32; by_mask.len()];
            for shift in [16, 24] {
                let mut start = [0usize; 257];
                for &k in &by_mask {
                    start[(k >> shift & 0xff) as usize + 1] += 1;
                }
                for b in 0..256 {
                    start[b + 1] += start[b];
                }
                for &k in &by_mask {
                    let slot = &mut start[(k >> shift & 0xff) as usize];
                    spare[*slot] = k;
                    *slot += 1;
                }
                std::mem::swap(&mut by_mask, &mut spare);
            }
            debug_assert!(by_mask.is_sorted());
            let mut has = vec![0u64; (1usize << self.n).div_ceil(64)];
            for c in &self.list {
                has[(c.mask >> 6) as usize] |= 1 << (c.mask & 63);
            }
            MaskIndex {
                by_mask,
                has,
                pairs: std::cell::RefCell::new(Vec::new()),
            }
        })
    }

    fn has(&self, mask: u32) -> bool {
        bit(&self.index().has, mask)
    }

    /// Whether two of the candidates can hold exactly the sensors of `mask`.
    fn pairable(&self, mask: u32) -> bool {
        let index = self.index();
        let mut memo = index.pairs.borrow_mut();
        let words = index.has.len();
        if memo.is_empty() {
            memo.resize(2 * words, 0);
        }
        let (w, b) = ((mask >> 6) as usize, mask & 63);
        if memo[w] >> b & 1 == 0 {
            let mut m = mask;
            let mut ok = false;
            while m != 0 && !ok {
                m = (m - 1) & mask;
                ok = bit(&index.has, m) && bit(&index.has, mask ^ m);
            }
            memo[w] |= 1 << b;
            memo[words + w] |= u64::from(ok) << b;
        }
        memo[words + w] >> b & 1 != 0
    }

    /// Positions of the candidates whose sensor set is exactly `mask`, ascending.
    fn with_mask(&self, mask: u32) -> impl Iterator<Item = u16> + '_ {
        let by_mask = &self.index().by_mask;
        let lo = by_mask.partition_point(|&k| k >> 16 < mask);
        by_mask[lo..]
            .iter()
            .take_while(move |&&k| k >> 16 == mask)
            .map(|&k| k as u16)
    }
}

/// A hash of small integer keys (sensor sets): one multiply, its high half folded down.
#[derive(Default)]
struct MaskHash(u64);

impl Hasher for MaskHash {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u32(u32::from(b));
        }
    }

    fn write_u32(&mut self, v: u32) {
        let x = (self.0 ^ u64::from(v)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = x ^ x >> 32;
    }
}

/// The members of a bit set of sensors, lowest first.
fn ones(mut set: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (set != 0).then(|| {
            let v = set.trailing_zeros() as usize;
            set &= set - 1;
            v
        })
    })
}

/// Per sensor `p`, the sensors that may have `p` as their parent: by joint cost (`allow_j`)
/// and by either cost (with `allow_k`), as bit sets.
fn children(allow_j: &[u32], allow_k: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let n = allow_j.len();
    let (mut any, mut joint) = (vec![0u32; n], vec![0u32; n]);
    for (c, (&aj, &ak)) in allow_j.iter().zip(allow_k).enumerate() {
        for p in ones(aj) {
            joint[p] |= 1 << c;
        }
        for p in ones(aj | ak) {
            any[p] |= 1 << c;
        }
    }
    (any, joint)
}

/// Bit `m` of a bit set over sensor sets.
fn bit(bits: &[u64], m: u32) -> bool {
    bits[(m >> 6) as usize] >> (m & 63) & 1 != 0
}

/// Where [`Node::head`] marks a (hips, chest) pair whose heads are still to be tried.
const PAIR: u8 = u8::MAX;
/// Where [`Node::placed`] marks a head not yet tested against the cutoff.
const HEAD: u8 = u8::MAX;

/// A node of the search pruned under a pass's limit, kept to be resumed by a wider pass.
#[derive(Clone, Copy)]
struct Node {
    /// The value it was pruned at (a lower bound of every plan below it).
    x: f64,
    /// Cost of the edges placed so far.
    cost: f64,
    used: u32,
    /// Index into [`Search::pairs`].
    pair: u16,
    /// The head sensor, or [`PAIR`].
    head: u8,
    /// Chains placed so far (or [`HEAD`]); theirs are positions in their hub's candidate list.
    placed: u8,
    chains: [u16; 3],
    /// The first candidate position of the next chain still to try.
    from: u16,
}

struct Search<'a> {
    n: usize,
    joint: &'a [f64],
    skip: &'a [f64],
    /// Cheapest parent edge per sensor (bound).
    min_in: Vec<f64>,
    /// Cheapest joint parent edge per sensor, less its cheapest parent edge (0 where a joint
    /// edge is the cheapest): what a skip edge can save on the sensor's joint edge.
    saving: Vec<f64>,
    /// Bound nodes by [`Search::node_bound`] too (off only for the test that holds the
    /// search to the one without it).
    tight: bool,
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
    /// Per sensor, the sensors it may be the parent of, by either cost and by joint cost
    /// ([`children`]).
    kids: Vec<u32>,
    kids_j: Vec<u32>,
    /// Sensors that may not be the head.
    forbid_head: u32,
    /// (hips–chest cost, hips, chest), cheapest first.
    pairs: Vec<(f64, usize, usize)>,
    /// Per pair, its heads cheapest first as a range of `head_list` (`u32::MAX` where not
    /// made yet).
    heads: Vec<(u32, u32)>,
    head_list: Vec<u8>,
    /// Chain candidates per hub, built on first use.
    cands: Vec<Option<Rc<HubCands>>>,
    /// The nodes this pass pruned under its limit (while fewer than `keep` plans were kept),
    /// in depth-first order.
    frontier: Vec<Node>,
    /// First-leg candidate positions per (hips, sensors left): a range of `legs`.
    first_legs: HashMap<u32, (usize, usize), BuildHasherDefault<MaskHash>>,
    legs: Vec<u16>,
    /// `false` for the plain search the tests hold this one to: every pass from the root,
    /// every candidate scanned.
    fast: bool,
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

    /// `true` (prune) where `x` is at or above the cutoff; keeps the smallest such `x`, and
    /// where the pass's limit (not a full list) pruned, keeps the node for the next pass.
    fn prune(&mut self, x: f64, node: impl FnOnce() -> Node) -> bool {
        let pruned = x >= self.cutoff();
        if pruned {
            if x < self.pruned_min {
                self.pruned_min = x;
            }
            if self.fast && self.best.len() < self.keep {
                self.frontier.push(Node { x, ..node() });
            }
        }
        pruned
    }

    /// The cheapest parent edges of the sensors not in `used`, summed in sensor order.
    fn bound(&self, used: u32) -> f64 {
        // The unused sensors' bits, lowest first: the same sum as filtering `0..n` (and as
        // `Iterator::sum`, which starts from -0.0), without a branch per sensor, the
        // running sum in a register.
        let mut rest = !used & self.all();
        let mut sum = -0.0;
        while rest != 0 {
            sum += self.min_in[rest.trailing_zeros() as usize];
            rest &= rest - 1;
        }
        sum
    }

    fn all(&self) -> u32 {
        (1u32 << self.n) - 1
    }

    /// A bound of the parent edges still to place when at most `skips` of them may be skip
    /// edges (one per one-middle chain still to place): every sensor not in `used` pays at
    /// least its cheapest joint edge, but for the `skips` with the largest savings, which pay
    /// at least their cheapest edge of any kind. Never below [`Self::bound`] (which lets every
    /// sensor take a skip edge), and above it where more sensors have a cheap skip parent
    /// than skip edges are left. Exact pruning either way: a plan below a node costs at
    /// least this much.
    #[inline]
    fn node_bound(&self, used: u32, skips: usize) -> f64 {
        if self.tight && self.short > 0 {
            self.skip_bound(used, skips)
        } else {
            self.bound(used)
        }
    }

    /// [`Self::node_bound`] where skip edges are bounded.
    fn skip_bound(&self, used: u32, skips: usize) -> f64 {
        // One pass over the unused sensors, lowest first: the plain bound's sum in its order,
        // the savings' total, and the `skips` largest savings, largest first (at most 4).
        let mut top = [0.0f64; 4];
        let k = skips.min(top.len());
        let mut rest = !used & self.all();
        let (mut plain, mut total) = (-0.0, 0.0);
        while rest != 0 {
            let v = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            plain += self.min_in[v];
            let mut x = self.saving[v];
            total += x;
            for slot in &mut top[..k] {
                if x > *slot {
                    std::mem::swap(&mut x, slot);
                }
            }
        }
        // Σ cheapest edge + the savings no skip edge is left for.
        let kept: f64 = top[..k].iter().sum();
        plain.max(plain + (total - kept))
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
    fn candidates(&mut self, hub: usize) -> Rc<HubCands> {
        if let Some(c) = &self.cands[hub] {
            return c.clone();
        }
        let n = self.n;
        // Room for the usual list at once rather than growing through a dozen copies: a
        // hub's three-sensor chains are about its allowed children's allowed children's
        // allowed children.
        let mut out = Vec::with_capacity(PARENTS * PARENTS * PARENTS + 2 * n * n);
        let ex = |cost: f64, v: usize| cost - self.min_in[v];
        let short = self.short > 0;
        let (aj, ak) = (&self.allow_j, &self.allow_k);
        let pj = |p: usize, c: usize| aj[c] & (1 << p) != 0;
        let pk = |p: usize, c: usize| ak[c] & (1 << p) != 0;
        // Each sensor's possible children as bit sets, walked lowest first: the same sensors
        // in the same order as a scan of `0..n` with the filters.
        let (kids, kids_j) = (&self.kids, &self.kids_j);
        for u in ones(kids[hub] & !(1 << hub)) {
            let xu_joint = ex(self.j(hub, u), u);
            let xu_skip = ex(self.k(hub, u), u);
            for w in ones(kids[u] & !(1 << hub | 1 << u)) {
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
                    for x in ones(kids_j[w] & !(1 << hub | 1 << u | 1 << w)) {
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
        let out = in_order(&out);
        let rc = Rc::new(HubCands {
            list: out,
            n,
            index: std::cell::OnceCell::new(),
        });
        self.cands[hub] = Some(rc.clone());
        rc
    }

    /// The (hips, chest) pairs, cheapest first.
    fn make_pairs(&mut self) {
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
        self.heads = vec![(u32::MAX, 0); pairs.len()];
        self.pairs = pairs;
    }

    /// A pass from the root: every (hips, chest) pair.
    fn run(&mut self) {
        for pair in 0..self.pairs.len() {
            self.pair(pair as u16);
            if self.nodes > self.budget {
                return;
            }
        }
    }

    /// Goes on from a node a narrower pass pruned, as the depth-first search would have.
    fn resume(&mut self, node: Node) {
        if node.head == PAIR {
            self.pair(node.pair);
        } else if node.placed == HEAD {
            self.head(node.pair, usize::from(node.head));
        } else {
            let mut chains = [0u16; 4];
            chains[..3].copy_from_slice(&node.chains);
            let (_, h, c) = self.pairs[usize::from(node.pair)];
            let at = Placed {
                pair: node.pair,
                h,
                c,
                e: usize::from(node.head),
                used: node.used,
                cost: node.cost,
            };
            self.limbs(at, &mut chains, usize::from(node.placed), node.from);
        }
    }

    /// One (hips, chest) pair and its heads.
    fn pair(&mut self, pair: u16) {
        let n = self.n;
        let (hc, h, c) = self.pairs[usize::from(pair)];
        let used = (1u32 << h) | (1 << c);
        // Neither hips nor chest needs a parent edge of its own beyond hips–chest.
        let node = Node {
            x: 0.0,
            cost: hc,
            used,
            pair,
            head: PAIR,
            placed: 0,
            chains: [0; 3],
            from: 0,
        };
        if self.prune(hc + self.node_bound(used, self.short), || node) {
            return;
        }
        // A pair's heads, cheapest first, depend on the pair alone: sorted when a pass first
        // reaches it (on the stack: a mask has at most 32 sensors) and kept for the wider
        // passes that resume it.
        let p = usize::from(pair);
        if self.heads[p].0 == u32::MAX {
            let mut buf = [(0i64, 0u8); 32];
            let mut m = 0;
            for e in 0..n {
                if used & (1 << e) == 0
                    && self.allow_j[e] & (1 << c) != 0
                    && self.forbid_head & (1 << e) == 0
                {
                    buf[m] = (total_key(self.j(c, e)), e as u8);
                    m += 1;
                }
            }
            buf[..m].sort_unstable();
            let start = self.head_list.len() as u32;
            self.head_list.extend(buf[..m].iter().map(|&(_, e)| e));
            self.heads[p] = (start, self.head_list.len() as u32);
        }
        let (start, end) = self.heads[p];
        for k in start..end {
            self.head(pair, usize::from(self.head_list[k as usize]));
            if self.nodes > self.budget {
                return;
            }
        }
    }

    /// One head of a (hips, chest) pair, and the limbs below.
    fn head(&mut self, pair: u16, e: usize) {
        let (hc, h, c) = self.pairs[usize::from(pair)];
        let used = (1u32 << h) | (1 << c) | (1 << e);
        let cost = hc + self.j(c, e);
        let node = Node {
            x: 0.0,
            cost,
            used,
            pair,
            head: e as u8,
            placed: HEAD,
            chains: [0; 3],
            from: 0,
        };
        if self.prune(cost + self.node_bound(used, self.short), || node) {
            return;
        }
        let at = Placed {
            pair,
            h,
            c,
            e,
            used,
            cost,
        };
        self.limbs(at, &mut [0; 4], 0, 0);
    }

    /// The hub of chain `k` (arms from the chest first, then legs from the hips).
    fn hub(at: &Placed, k: usize) -> (Limb, usize) {
        if k < 2 {
            (Limb::Arm, at.c)
        } else {
            (Limb::Leg, at.h)
        }
    }

    /// Places the remaining chains: arms (from the chest) first, then legs (from the hips).
    /// `chains[..placed]` are placed (positions in their hubs' candidate lists); the next
    /// chain's candidates are tried from position `from`.
    fn limbs(&mut self, at: Placed, chains: &mut [u16; 4], placed: usize, from: u16) {
        self.nodes += 1;
        if self.nodes > self.budget {
            return;
        }
        if placed == 4 {
            if at.used.count_ones() as usize == self.n {
                self.finish(&at, *chains);
            }
            return;
        }
        let (_, hub) = Self::hub(&at, placed);
        let cands = self.candidates(hub);
        let mut shorts_used = 0;
        for (k, &pos) in chains[..placed].iter().enumerate() {
            let (_, hk) = Self::hub(&at, k);
            shorts_used += usize::from(self.cand_at(hk, pos).len == 2);
        }
        let shorts_left = self.short - shorts_used;
        // The whole node, where fewer skip edges are left than sensors with a cheap skip
        // parent: one test instead of one per candidate. (With three or four left the bound
        // is hardly above the plain one, and the test costs more than it prunes: measured on
        // 11-sensor takes.)
        if self.tight && self.short > 0 && shorts_left <= 2 {
            let x = at.cost + self.node_bound(at.used, shorts_left);
            let node = || {
                let mut kept = [0u16; 3];
                kept.copy_from_slice(&chains[..3]);
                Node {
                    x: 0.0,
                    cost: at.cost,
                    used: at.used,
                    pair: at.pair,
                    head: at.e as u8,
                    placed: placed as u8,
                    chains: kept,
                    from,
                }
            };
            if self.prune(x, node) {
                return;
            }
        }
        let chains_left = 4 - placed;
        let rules = Rules {
            allow_short: shorts_left > 0,
            allow_long: shorts_left < chains_left,
            // The second chain of a pair has a larger end sensor than the first.
            min_end: if placed % 2 == 1 {
                let (_, hp) = Self::hub(&at, placed - 1);
                Some(self.cand_at(hp, chains[placed - 1]).end())
            } else {
                None
            },
            bound: self.bound(at.used),
            legs_left: self.fast && placed == 1,
        };
        let rest = !at.used & self.all();
        if self.fast && placed == 3 {
            // The last chain must hold every sensor left: only candidates of exactly that set.
            for pos in cands.with_mask(rest) {
                if pos >= from
                    && !self.passes_over(&at, &cands, pos, &rules)
                    && self.step(&at, chains, placed, &cands, pos, &rules)
                {
                    return;
                }
            }
        } else if self.fast && placed == 2 {
            // The first leg leaves the second leg's sensors: only sets whose rest is a
            // candidate too, tried in list order. Many nodes leave the same legs to place.
            let (start, end) = self.first_legs(at.h, &cands, rest);
            for k in start..end {
                let pos = self.legs[k];
                if pos >= from
                    && !self.passes_over(&at, &cands, pos, &rules)
                    && self.step(&at, chains, placed, &cands, pos, &rules)
                {
                    break;
                }
            }
        } else {
            // The arms scan long lists: the node's share of each candidate's value (the sum
            // as the step makes it) and the cutoff held across the candidates passed over,
            // since only a step can move the cutoff.
            let base = at.cost + rules.bound;
            let mut cutoff = self.cutoff();
            let first = usize::from(from);
            for (pos, cand) in cands.list.iter().enumerate().skip(first) {
                if base + cand.excess < cutoff && rules.rejects(&at, cand) {
                    continue;
                }
                if self.step(&at, chains, placed, &cands, pos as u16, &rules) {
                    return;
                }
                cutoff = self.cutoff();
            }
        }
    }

    /// The positions (ascending) of the candidates from `hips` that hold some of `rest` and
    /// leave a candidate's sensor set, as a range of `self.legs`.
    fn first_legs(&mut self, hips: usize, cands: &HubCands, rest: u32) -> (usize, usize) {
        let key = (hips as u32) << 16 | rest;
        if let Some(&r) = self.first_legs.get(&key) {
            return r;
        }
        let start = self.legs.len();
        let mut m = rest;
        while m != 0 {
            m = (m - 1) & rest;
            // Every candidate holds two or three sensors: `has` tests the size too.
            if cands.has(m) && cands.has(rest ^ m) {
                self.legs.extend(cands.with_mask(m));
            }
        }
        self.legs[start..].sort_unstable();
        let r = (start, self.legs.len());
        self.first_legs.insert(key, r);
        r
    }

    fn cand_at(&self, hub: usize, pos: u16) -> Cand {
        self.cands[hub]
            .as_ref()
            .map_or(Cand::NONE, |c| c.list[usize::from(pos)])
    }

    /// Whether [`Self::step`] would pass over candidate `pos` having changed nothing: the
    /// cutoff does not prune at it, and the rules reject it. Tested in the scan itself, so
    /// the many candidates a node rejects (a sensor taken, the wrong length, the pair's
    /// order) cost no call; the values and tests are the step's own.
    #[inline]
    fn passes_over(&self, at: &Placed, cands: &HubCands, pos: u16, rules: &Rules) -> bool {
        let cand = &cands.list[usize::from(pos)];
        at.cost + rules.bound + cand.excess < self.cutoff() && rules.rejects(at, cand)
    }

    /// Tries candidate `pos` as chain `placed`; `true` where the node is done (the cutoff
    /// pruned it, or the budget ran out).
    fn step(
        &mut self,
        at: &Placed,
        chains: &mut [u16; 4],
        placed: usize,
        cands: &HubCands,
        pos: u16,
        rules: &Rules,
    ) -> bool {
        let cand = cands.list[usize::from(pos)];
        let node = || {
            let mut kept = [0u16; 3];
            kept.copy_from_slice(&chains[..3]);
            Node {
                x: 0.0,
                cost: at.cost,
                used: at.used,
                pair: at.pair,
                head: at.e as u8,
                placed: placed as u8,
                chains: kept,
                from: pos,
            }
        };
        if self.prune(at.cost + rules.bound + cand.excess, node) {
            // Sorted by excess: nothing later can beat the cutoff either.
            return true;
        }
        if rules.rejects(at, &cand) {
            return false;
        }
        // The hips' candidates only here, where a leg would be placed next: a node whose
        // arms all prune builds no list it never reads.
        if rules.legs_left
            && !self
                .candidates(at.h)
                .pairable(!(at.used | cand.mask) & self.all())
        {
            return false;
        }
        let chain_cost = cand.excess + cand.sensors().map(|s| self.min_in[s]).sum::<f64>();
        let next = Placed {
            used: at.used | cand.mask,
            cost: at.cost + chain_cost,
            ..*at
        };
        chains[placed] = pos;
        self.limbs(next, chains, placed + 1, 0);
        self.nodes > self.budget
    }

    /// Offers the complete plan of `chains`.
    fn finish(&mut self, at: &Placed, chains: [u16; 4]) {
        let plan = Plan {
            cost: at.cost,
            hips: at.h,
            chest: at.c,
            head: at.e,
            chains: chains
                .iter()
                .enumerate()
                .map(|(k, &pos)| {
                    let (limb, hub) = Self::hub(at, k);
                    let cand = self.cand_at(hub, pos);
                    Chain {
                        limb,
                        sensors: cand.sensors().collect(),
                        places: cand.places[..usize::from(cand.len)]
                            .iter()
                            .map(|&p| usize::from(p))
                            .collect(),
                    }
                })
                .collect(),
        };
        self.offer(plan);
    }
}

/// Hips, chest, head and the sensors and cost placed so far.
#[derive(Clone, Copy)]
struct Placed {
    pair: u16,
    h: usize,
    c: usize,
    e: usize,
    used: u32,
    cost: f64,
}

/// What the next chain of a node may be, and the node's bound.
struct Rules {
    allow_short: bool,
    allow_long: bool,
    min_end: Option<usize>,
    bound: f64,
    /// For the second arm (fast search): the hips' candidates must hold the rest.
    legs_left: bool,
}

impl Rules {
    /// Whether `cand` cannot be the next chain below `at`: a sensor of it is taken, it has
    /// the wrong length, or it breaks the pair's order.
    #[inline]
    fn rejects(&self, at: &Placed, cand: &Cand) -> bool {
        let long = cand.len == 3;
        cand.mask & at.used != 0
            || (long && !self.allow_long)
            || (!long && !self.allow_short)
            || self.min_end.is_some_and(|m| cand.end() <= m)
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
    /// Nodes visited (for the tests of the bounds).
    pub(crate) nodes: u64,
}

/// Searches all body plans of `n` sensors (11 to 15) and returns the `keep` cheapest, its
/// nodes bounded by the cheapest edges alone: the positional fallback's wide searches, which
/// can run out of budget, where any other bound would change which plans a budget-limited
/// search finds.
pub(crate) fn search(n: usize, joint: &[f64], skip: &[f64], keep: usize) -> PlanSearch {
    search_bounded(n, joint, skip, keep, 0, true, false)
}

/// [`search`] on the joint fits' costs: the same plans, its nodes bounded by the skip edges
/// left too ([`Search::node_bound`]).
pub(crate) fn search_fits(n: usize, joint: &[f64], skip: &[f64], keep: usize) -> PlanSearch {
    search_without_heads(n, joint, skip, keep, 0)
}

/// [`search_fits`] among plans whose head is none of the sensors in the bit set
/// `forbid_head`. A search that runs out of budget is done again as [`search`] does it, so
/// that even then the plans are the ones the plain bound finds (an exhaustive search finds
/// the same plans either way).
pub(crate) fn search_without_heads(
    n: usize,
    joint: &[f64],
    skip: &[f64],
    keep: usize,
    forbid_head: u32,
) -> PlanSearch {
    let r = search_with(n, joint, skip, keep, forbid_head, true);
    if r.exhaustive {
        r
    } else {
        search_bounded(n, joint, skip, keep, forbid_head, true, false)
    }
}

/// Each wider pass's limit over the last (and over the lowest value it pruned at).
const WIDEN: f64 = 1.25;

/// The search, `fast` or plain (see [`Search::fast`]): the same plans in the same order.
fn search_with(
    n: usize,
    joint: &[f64],
    skip: &[f64],
    keep: usize,
    forbid_head: u32,
    fast: bool,
) -> PlanSearch {
    search_bounded(n, joint, skip, keep, forbid_head, fast, true)
}

/// [`search_with`], its nodes bounded by [`Search::node_bound`] where `tight` (the same plans
/// in the same order either way; the test holds them to it).
fn search_bounded(
    n: usize,
    joint: &[f64],
    skip: &[f64],
    keep: usize,
    forbid_head: u32,
    fast: bool,
    tight: bool,
) -> PlanSearch {
    debug_assert!((11..=15).contains(&n));
    let min_in: Vec<f64> = (0..n)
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
    // What a skip edge saves on a sensor's cheapest joint edge (none without one-middle
    // chains); an infinite joint cost saves nothing the bound could use (∞ − ∞ is no number).
    let saving = if n < 15 {
        (0..n)
            .map(|v| {
                let j = (0..n)
                    .filter(|&u| u != v)
                    .map(|u| joint[u * n + v])
                    .fold(f64::INFINITY, f64::min);
                if j.is_finite() {
                    (j - min_in[v]).max(0.0)
                } else {
                    0.0
                }
            })
            .collect()
    } else {
        Vec::new()
    };
    let allow_j = allowed(n, joint, PARENTS);
    let allow_k = if n < 15 {
        allowed(n, skip, PARENTS)
    } else {
        vec![0; n]
    };
    let (kids, kids_j) = children(&allow_j, &allow_k);
    let mut s = Search {
        n,
        joint,
        skip,
        min_in,
        saving,
        tight,
        short: 15 - n,
        keep: keep.max(1),
        best: Vec::new(),
        nodes: 0,
        budget: 3_000_000,
        limit: f64::INFINITY,
        pruned_min: f64::INFINITY,
        cands: vec![None; n],
        forbid_head,
        allow_j,
        allow_k,
        kids,
        kids_j,
        pairs: Vec::new(),
        heads: Vec::new(),
        head_list: Vec::new(),
        frontier: Vec::new(),
        first_legs: HashMap::default(),
        legs: Vec::new(),
        fast,
    };
    s.make_pairs();
    // Iterative widening: search under a cutoff just above the lower bound of any plan, and
    // widen it until enough plans are found. Each pass prunes hard; the first plans a wide
    // search finds are poor and would let almost everything through.
    let sum: f64 = s.min_in.iter().sum();
    let top = s.min_in.iter().copied().fold(0.0, f64::max);
    let lb = (sum - top).max(1e-300);
    if fast {
        widen_resuming(&mut s, lb);
    } else {
        widen_restarting(&mut s, lb);
    }
    PlanSearch {
        exhaustive: s.nodes <= s.budget,
        nodes: s.nodes,
        plans: s.best,
    }
}

/// Each pass goes on only from the nodes the last one pruned under its limit, in
/// depth-first order, keeping the plans found: the plans and their order are those of a
/// search from the root under the last limit. A plan an earlier pass found costs less than
/// that pass's limit, and one found later at least as much (a pruned node's value bounds
/// every plan below it), so no tie between passes reorders; within a pass the nodes go in
/// the order a full pass would reach them, and the kept plans only prune what a full pass
/// prunes once it has found them. The one difference: a full pass counts again the nodes of
/// the earlier ones against the budget.
fn widen_resuming(s: &mut Search<'_>, lb: f64) {
    s.limit = lb * 1.05;
    s.run();
    while s.best.len() < s.keep && s.nodes <= s.budget && !s.frontier.is_empty() {
        let todo = std::mem::take(&mut s.frontier);
        let low = todo.iter().map(|v| v.x).fold(f64::INFINITY, f64::min);
        if low == f64::INFINITY {
            // No cutoff passes an infinite value: nothing below these nodes can be kept.
            break;
        }
        // Any limit above the `keep`-th plan's cost gives the same plans: grow it in small
        // steps (each pass is cheap) and never to a pass with nothing to do.
        s.limit = (s.limit * WIDEN).max(low * WIDEN);
        for node in todo {
            s.resume(node);
            if s.nodes > s.budget {
                break;
            }
        }
    }
}

/// The plain widening: every pass from the root, under limits from a fixed schedule.
fn widen_restarting(s: &mut Search<'_>, lb: f64) {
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

    /// Costs around a random body plan of `n` sensors in random order: true edges cheap,
    /// every other pair anywhere from as cheap to fifty times dearer, symmetric; with
    /// `coarse`, rounded to multiples of 1/256, so that many plans tie exactly and every sum
    /// and difference of costs is exact (a bound then never rounds above a plan's cost, as
    /// it can by an ulp between plans within an ulp of each other).
    fn random_costs(n: usize, seed: u64, coarse: bool) -> (Vec<f64>, Vec<f64>) {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        // One of the middle two parts dropped from as many chains as sensors are missing.
        let mut drop = Vec::new();
        for (k, pair) in [
            [Part::LeftUpperArm, Part::LeftForearm],
            [Part::RightUpperArm, Part::RightForearm],
            [Part::LeftThigh, Part::LeftShin],
            [Part::RightThigh, Part::RightShin],
        ]
        .into_iter()
        .enumerate()
        {
            if k < 15 - n {
                drop.push(pair[usize::from(next() < 0.5)]);
            }
        }
        let mut parts: Vec<Part> = Part::ALL
            .into_iter()
            .filter(|p| !drop.contains(p))
            .collect();
        for i in (1..n).rev() {
            parts.swap(i, (next() * (i + 1) as f64) as usize % (i + 1));
        }
        let (mut j, mut k) = costs(&parts);
        let round = |x: f64| {
            if coarse {
                (x * 256.0).round() / 256.0
            } else {
                x
            }
        };
        for a in 0..n {
            for b in a + 1..n {
                let (ja, ka) = (j[a * n + b], k[a * n + b]);
                let jv = round(if ja < 1.0 {
                    0.01 + 0.02 * next()
                } else {
                    0.01 + 0.5 * next()
                });
                let kv = round(if ka < 1.0 {
                    0.01 + 0.02 * next()
                } else {
                    0.01 + 0.5 * next()
                });
                for (m, v) in [(&mut j, jv), (&mut k, kv)] {
                    m[a * n + b] = v;
                    m[b * n + a] = v;
                }
            }
        }
        (j, k)
    }

    /// Bounding nodes by the skip edges left prunes nothing a plan can come from: the same
    /// plans, in the same order, to the bit, as bounding them by the cheapest edges alone
    /// (and in fewer nodes somewhere; on real 13-sensor takes the search costs a third to a
    /// half less).
    #[test]
    fn the_skip_edges_bound_finds_the_same_plans() {
        let (mut fewer, mut compared) = (0, 0);
        for seed in 0..150u64 {
            let n = 11 + (seed % 4) as usize;
            let (j, k) = random_costs(n, seed, seed % 3 == 0);
            for (keep, forbid) in [(6, 0), (1, 1u32 << (seed % n as u64))] {
                let t = search_bounded(n, &j, &k, keep, forbid, true, true);
                let l = search_bounded(n, &j, &k, keep, forbid, true, false);
                let (tn, ln) = (t.nodes, l.nodes);
                assert_eq!(t.exhaustive, l.exhaustive, "seed {seed}");
                assert_eq!(t.plans, l.plans, "seed {seed} keep {keep}");
                for (a, b) in t.plans.iter().zip(&l.plans) {
                    assert_eq!(a.cost.to_bits(), b.cost.to_bits(), "seed {seed}");
                }
                fewer += usize::from(tn < ln);
                compared += t.plans.len();
            }
        }
        assert!(compared >= 600, "the searches must find plans");
        assert!(fewer > 0, "the bound must prune somewhere");
    }

    /// The one-word sort of a hub's candidates gives the full keys' order, ties and
    /// near-ties too.
    #[test]
    fn candidates_are_in_the_full_keys_order() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut runs = 0;
        for len in [0, 1, 2, 7, 300, 2000] {
            // Excesses from a few values, some a few ulps apart (alike in the one-word keys'
            // high bits), some far apart, signed zeros, an infinity, sensors and places at
            // random: ties of every kind.
            let base = [0.0, -0.0, 0.25, 1.0, -3.5, f64::INFINITY, 1e-9];
            let list: Vec<Cand> = (0..len)
                .map(|_| {
                    let r = next();
                    let x = base[(r % 7) as usize];
                    let x = if r >> 3 & 1 == 1 && x.is_finite() && x != 0.0 {
                        f64::from_bits(x.to_bits() + (r >> 4) % 5)
                    } else {
                        x
                    };
                    let s = [(r >> 8) % 15, (r >> 12) % 15, (r >> 16) % 15].map(|v| v as u8);
                    Cand {
                        excess: x,
                        mask: 1 << s[0] | 1 << s[1],
                        s,
                        places: [(r >> 20) % 3, (r >> 22) % 3, 2].map(|v| v as u8),
                        len: 2 + ((r >> 24) % 2) as u8,
                    }
                })
                .collect();
            let full = |i: usize, c: &Cand| {
                let excess = total_key(c.excess).cast_unsigned() ^ (1 << 63);
                u128::from(excess) << 64 | u128::from(c.tiebreak()) << 32 | i as u128
            };
            let mut keys: Vec<u128> = list.iter().enumerate().map(|(i, c)| full(i, c)).collect();
            keys.sort_unstable();
            runs += keys.windows(2).filter(|w| w[0] >> 80 == w[1] >> 80).count();
            let want: Vec<Cand> = keys.iter().map(|&k| list[k as u32 as usize]).collect();
            let got = in_order(&list);
            assert_eq!(got.len(), want.len());
            for (a, b) in got.iter().zip(&want) {
                assert_eq!(
                    (a.excess.to_bits(), a.tiebreak()),
                    (b.excess.to_bits(), b.tiebreak()),
                    "len {len}"
                );
            }
        }
        assert!(
            runs > 1000,
            "the lists must hold runs alike in the high bits: {runs}"
        );
    }

    /// The search that resumes pruned nodes and looks up the last chains by sensor set finds
    /// the same plans, in the same order, to the bit, as the plain search from the root.
    #[test]
    fn the_fast_search_finds_the_plain_searchs_plans() {
        let cases: u64 = std::env::var("KOKKAKU_PLAN_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(150);
        let mut compared = 0;
        for seed in 0..cases {
            let n = 11 + (seed % 5) as usize;
            let (j, k) = random_costs(n, seed, seed % 3 == 0);
            for (keep, forbid) in [(6, 0), (1, 1u32 << (seed % n as u64))] {
                let fast = search_with(n, &j, &k, keep, forbid, true);
                let plain = search_with(n, &j, &k, keep, forbid, false);
                assert_eq!(fast.exhaustive, plain.exhaustive, "seed {seed}");
                assert_eq!(fast.plans.len(), plain.plans.len(), "seed {seed}");
                for (a, b) in fast.plans.iter().zip(&plain.plans) {
                    assert_eq!(
                        a.cost.to_bits(),
                        b.cost.to_bits(),
                        "seed {seed} keep {keep}\n{:?}\n{:?}",
                        fast.plans.iter().map(|p| p.cost).collect::<Vec<_>>(),
                        plain.plans.iter().map(|p| p.cost).collect::<Vec<_>>()
                    );
                    assert_eq!(a, b, "seed {seed}");
                }
                compared += fast.plans.len();
            }
        }
        assert!(compared as u64 >= 6 * cases, "the searches must find plans");
    }
}
