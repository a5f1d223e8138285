#include "core/engine/scratch_id.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include "core/dsp/rigid_fit.hpp"

namespace core::engine {

Status ScratchIdentifier::configure(const MarkerModel* model,
                                    const ScratchParams& params) noexcept {
  if (model == nullptr || model->validate() != Status::kOk) {
    return Status::kInvalidArgument;
  }
  model_ = model;
  params_ = params;
  for (auto& a : adj_) {
    a.clear();
  }
  // Keep each marker's tightest constraints.
  for (std::size_t m = 0; m < model->marker_count; ++m) {
    FixedVector<Neighbor, kMaxNeighbors>& list = adj_[m];
    for (const DistanceConstraint& c : model->constraints) {
      if (c.a != m && c.b != m) {
        continue;
      }
      Neighbor nb;
      nb.other = c.a == m ? c.b : c.a;
      nb.mean_mm = c.mean_mm;
      nb.tol_mm = params.margin_std *
                      std::sqrt(c.std_mm * c.std_mm + 2.0F * model->noise_mm * model->noise_mm) +
                  params.tol_mm;
      if (!list.full()) {
        (void)list.push_back(nb);
        continue;
      }
      std::size_t worst = 0;
      for (std::size_t k = 1; k < list.size(); ++k) {
        if (list[k].tol_mm > list[worst].tol_mm) {
          worst = k;
        }
      }
      if (nb.tol_mm < list[worst].tol_mm) {
        list[worst] = nb;
      }
    }
  }
  // Both ends must see a constraint, or forward checking would narrow one way only.
  for (std::size_t m = 0; m < model->marker_count; ++m) {
    for (std::size_t k = 0; k < adj_[m].size();) {
      const Neighbor& nb = adj_[m][k];
      bool back = false;
      for (const Neighbor& o : adj_[nb.other]) {
        back = back || o.other == m;
      }
      if (back) {
        ++k;
        continue;
      }
      adj_[m][k] = adj_[m][adj_[m].size() - 1];
      (void)adj_[m].pop_back();
    }
  }
  cluster_of_.fill(-1);
  for (std::size_t c = 0; c < model->clusters.size(); ++c) {
    for (std::size_t i = 0; i < model->clusters[c].members.size(); ++i) {
      cluster_of_[model->clusters[c].members[i]] = static_cast<std::int8_t>(c);
    }
  }
  return Status::kOk;
}

ScratchResult ScratchIdentifier::identify(const Vec3f* anchor_mm, const std::uint8_t* anchored,
                                          const Vec3f* points, std::size_t npoints,
                                          bool allow_fresh, std::uint32_t budget,
                                          std::int16_t* point_of_marker) noexcept {
  ScratchResult res;
  n_ = model_ == nullptr ? 0 : model_->marker_count;
  for (std::size_t m = 0; m < n_; ++m) {
    point_of_marker[m] = -1;
  }
  if (n_ == 0 || npoints == 0) {
    return res;
  }
  pts_ = points;
  npts_ = std::min(npoints, kMaxPoints);
  allow_fresh_ = allow_fresh;
  Bits all{};
  for (std::size_t p = 0; p < npts_; ++p) {
    all[p / 64] |= std::uint64_t{1} << (p % 64);
  }
  used_ = Bits{};
  trail_size_ = 0;
  for (std::size_t m = 0; m < n_; ++m) {
    anchored_[m] = anchored != nullptr ? anchored[m] : 0;
    if (anchored_[m] != 0) {
      anchor_[m] = anchor_mm[m];
    }
    cur_[m] = kUnknown;
    best_[m] = -1;
    nknown_[m] = 0;
    dom_[m] = all;
  }
  work_ = 0;
  budget_ = budget;
  limit_ = budget;
  for (std::size_t m = 0; m < n_; ++m) {
    if (anchored_[m] == 0) {
      continue;
    }
    for (const Neighbor& nb : adj_[m]) {
      if (!known(nb.other)) {
        narrow(nb.other, nb, anchor_[m]);
        ++nknown_[nb.other];
      }
    }
  }
  trail_size_ = 0;  // the anchors' narrowing is never undone
  final_.fill(-1);
  int labeled_total = 0;
  float cost_total = 0.0F;
  if (!allow_fresh) {
    for (std::size_t m = 0; m < n_; ++m) {
      in_comp_[m] = anchored_[m] != 0 ? 0 : 1;
    }
    search_component(budget_);
    for (std::size_t m = 0; m < n_; ++m) {
      final_[m] = best_[m];
    }
    labeled_total = std::max(best_labeled_, 0);
    cost_total = best_cost_;
  } else {
    // One connected component of the constraint graph at a time: components share no
    // constraint, so each is labeled on its own (jointly, the seeds of every component would
    // multiply), and its labeling is then fixed like an anchor. Inside a component, a marker
    // whose chain to the labeled ones is broken (an absent marker) may seed again.
    std::array<std::uint8_t, kMaxMarkers> done{};
    std::array<std::uint8_t, kMaxMarkers> queue{};
    for (;;) {
      int root = -1;
      std::size_t most = 0;
      int open_markers = 0;
      for (std::size_t m = 0; m < n_; ++m) {
        if (anchored_[m] != 0 || done[m] != 0) {
          continue;
        }
        ++open_markers;
        if (root < 0 || adj_[m].size() > most) {
          most = adj_[m].size();
          root = static_cast<int>(m);
        }
      }
      if (root < 0 || work_ >= budget_) {
        break;
      }
      in_comp_.fill(0);
      std::size_t size = 0;
      std::size_t head = 0;
      queue[size++] = static_cast<std::uint8_t>(root);
      in_comp_[static_cast<std::size_t>(root)] = 1;
      while (head < size) {
        const std::size_t m = queue[head++];
        for (const Neighbor& nb : adj_[m]) {
          if (in_comp_[nb.other] == 0 && anchored_[nb.other] == 0 && done[nb.other] == 0) {
            in_comp_[nb.other] = 1;
            queue[size++] = nb.other;
          }
        }
      }
      // The component's share of the budget, by size.
      const std::uint32_t left = budget_ - work_;
      const auto share = static_cast<std::uint32_t>(static_cast<std::uint64_t>(left) * size /
                                                    static_cast<std::uint64_t>(open_markers));
      search_component(work_ + std::max<std::uint32_t>(share, 1U));
      int fixed = 0;
      for (std::size_t k = 0; k < size; ++k) {
        const std::size_t m = queue[k];
        done[m] = 1;
        if (best_[m] < 0) {
          continue;
        }
        const auto p = static_cast<std::size_t>(best_[m]);
        final_[m] = best_[m];
        anchored_[m] = 1;
        anchor_[m] = pts_[p];
        used_[p / 64] |= std::uint64_t{1} << (p % 64);
        ++fixed;
      }
      labeled_total += fixed;
      cost_total += fixed > 0 ? best_cost_ : 0.0F;
    }
  }
  res.labeled = labeled_total;
  res.cost = cost_total;
  res.work = work_;
  res.budget_exhausted = work_ >= budget_;
  for (std::size_t m = 0; m < n_; ++m) {
    point_of_marker[m] = final_[m];
  }
  return res;
}

void ScratchIdentifier::search_component(std::uint32_t limit) noexcept {
  best_labeled_ = -1;
  best_cost_ = 0.0F;
  int members = 0;
  for (std::size_t m = 0; m < n_; ++m) {
    members += in_comp_[m];
    cur_[m] = kUnknown;
  }
  int free_points = 0;
  for (std::size_t w = 0; w < kWords; ++w) {
    std::uint64_t bits = ~used_[w];
    if (w * 64 + 64 > npts_) {
      bits &= npts_ > w * 64 ? (std::uint64_t{1} << (npts_ - w * 64)) - 1U : 0U;
    }
    free_points += std::popcount(bits);
  }
  full_ = std::min(members, free_points);
  // Pass 1: one greedy descent (cheapest candidate, no alternatives) from every seed: cheap,
  // and on clean data it already finds the complete labeling. Pass 2: branch and bound with
  // the rest of the budget, bounded by what pass 1 found.
  const std::uint32_t saved_budget = budget_;
  budget_ = std::min(budget_, limit);
  limit_ = budget_;
  greedy_ = true;
  max_branch_ = 1;
  dfs(0, 0.0F);
  greedy_ = false;
  max_branch_ = kMaxBranch;
  limit_ = budget_;
  dfs(0, 0.0F);
  budget_ = saved_budget;
}

void ScratchIdentifier::narrow(std::size_t n, const Neighbor& nb, const Vec3f& at) noexcept {
  Bits& d = dom_[n];
  for (std::size_t w = 0; w < kWords; ++w) {
    std::uint64_t bits = d[w] & ~used_[w];
    while (bits != 0U) {
      const int b = std::countr_zero(bits);
      bits &= bits - 1U;
      ++work_;
      const std::size_t q = w * 64 + static_cast<std::size_t>(b);
      const float dist = (pts_[q] - at).norm();
      if (std::fabs(dist - nb.mean_mm) > nb.tol_mm) {
        d[w] &= ~(std::uint64_t{1} << b);
      }
    }
  }
  work_ += 4U;  // the bookkeeping of one narrowing
}

int ScratchIdentifier::available(std::size_t m) const noexcept {
  int c = 0;
  for (std::size_t w = 0; w < kWords; ++w) {
    c += std::popcount(dom_[m][w] & ~used_[w]);
  }
  return c;
}

int ScratchIdentifier::pick(bool* seed) noexcept {
  // Most constrained open marker of the component with a known neighbour; else (scratch) a
  // seed: the component's first marker, or one whose chain to the labeled ones is broken.
  int best = -1;
  int best_avail = 0;
  int best_known = 0;
  for (std::size_t m = 0; m < n_; ++m) {
    if (in_comp_[m] == 0 || cur_[m] != kUnknown || anchored_[m] != 0 || nknown_[m] == 0) {
      continue;
    }
    const int a = available(m);
    if (best < 0 || a < best_avail || (a == best_avail && nknown_[m] > best_known)) {
      best = static_cast<int>(m);
      best_avail = a;
      best_known = nknown_[m];
    }
  }
  *seed = false;
  if (best >= 0 || !allow_fresh_) {
    return best;
  }
  // The best-connected open marker.
  float most = 0.0F;
  for (std::size_t m = 0; m < n_; ++m) {
    if (in_comp_[m] == 0 || cur_[m] != kUnknown || anchored_[m] != 0) {
      continue;
    }
    const auto sel = static_cast<float>(adj_[m].size());
    if (best < 0 || sel > most) {
      most = sel;
      best = static_cast<int>(m);
    }
  }
  *seed = best >= 0;
  return best;
}

float ScratchIdentifier::residual(std::size_t m, std::size_t p) noexcept {
  float r2 = 0.0F;
  for (const Neighbor& nb : adj_[m]) {
    if (!known(nb.other)) {
      continue;
    }
    const float e = ((pts_[p] - pos_of(nb.other)).norm() - nb.mean_mm) / nb.tol_mm;
    r2 += e * e;
  }
  work_ += static_cast<std::uint32_t>(adj_[m].size());
  return r2;
}

void ScratchIdentifier::dfs(int labeled, float cost) noexcept {
  // Every partial labeling is a solution (the open markers absent): keep the best so far, so
  // that an exhausted budget still returns the deepest consistent labeling.
  if (labeled > best_labeled_ || (labeled == best_labeled_ && cost < best_cost_)) {
    best_labeled_ = labeled;
    best_cost_ = cost;
    for (std::size_t m = 0; m < n_; ++m) {
      best_[m] = cur_[m] >= 0 ? cur_[m] : std::int16_t{-1};
    }
  }
  if (work_ >= budget_ || work_ >= limit_ || best_labeled_ >= full_) {
    return;
  }
  // Bound: every open marker with a candidate left could still be labeled.
  int ub = labeled;
  for (std::size_t m = 0; m < n_; ++m) {
    if (in_comp_[m] != 0 && cur_[m] == kUnknown && anchored_[m] == 0 &&
        (allow_fresh_ || nknown_[m] > 0) && available(m) > 0) {
      ++ub;
    }
  }
  if (ub < best_labeled_ || (ub == best_labeled_ && cost >= best_cost_)) {
    return;
  }
  bool seed = false;
  const int mi = pick(&seed);
  if (mi < 0) {
    return;
  }
  const auto m = static_cast<std::size_t>(mi);
  // Candidates cheapest first.
  std::array<std::int16_t, kMaxPoints> cand{};
  std::array<float, kMaxPoints> cc{};
  std::size_t nc = 0;
  for (std::size_t w = 0; w < kWords; ++w) {
    std::uint64_t bits = dom_[m][w] & ~used_[w];
    while (bits != 0U) {
      const int b = std::countr_zero(bits);
      bits &= bits - 1U;
      const std::size_t p = w * 64 + static_cast<std::size_t>(b);
      const float r2 = seed ? 0.0F : residual(m, p);
      std::size_t k = nc++;
      while (k > 0 && cc[k - 1] > r2) {
        cand[k] = cand[k - 1];
        cc[k] = cc[k - 1];
        --k;
      }
      cand[k] = static_cast<std::int16_t>(p);
      cc[k] = r2;
    }
  }
  const std::size_t tries = seed ? nc : std::min(nc, max_branch_);
  const std::uint32_t outer_limit = limit_;
  for (std::size_t k = 0; k < tries; ++k) {
    if (work_ >= budget_ || work_ >= outer_limit) {
      break;
    }
    const auto p = static_cast<std::size_t>(cand[k]);
    if (!rigid_ok(m, pts_[p])) {
      continue;
    }
    if (seed) {
      // Each seed point gets its share of what is left, so that a bad first seed cannot spend
      // the whole budget.
      const std::uint32_t left = std::min(budget_, outer_limit) - work_;
      limit_ = work_ + left / static_cast<std::uint32_t>(tries - k);
    }
    try_value(m, cand[k], labeled, cost + cc[k]);
    limit_ = outer_limit;
  }
  if (greedy_ && tries > 0 && !seed) {
    return;  // first pass: one descent per seed
  }
  // Absent (occluded, or a candidate that belongs to nobody).
  cur_[m] = kAbsent;
  dfs(labeled, cost);
  cur_[m] = kUnknown;
}

void ScratchIdentifier::try_value(std::size_t m, std::int16_t p, int labeled, float cost) noexcept {
  const auto pu = static_cast<std::size_t>(p);
  const std::size_t mark = trail_size_;
  cur_[m] = p;
  used_[pu / 64] |= std::uint64_t{1} << (pu % 64);
  for (const Neighbor& nb : adj_[m]) {
    const std::size_t o = nb.other;
    if (known(o) || cur_[o] == kAbsent) {
      continue;
    }
    if (trail_size_ < kTrail) {
      trail_[trail_size_].marker = static_cast<std::uint8_t>(o);
      trail_[trail_size_].dom = dom_[o];
      ++trail_size_;
      narrow(o, nb, pts_[pu]);
    }
    ++nknown_[o];
  }
  dfs(labeled + 1, cost);
  for (const Neighbor& nb : adj_[m]) {
    const std::size_t o = nb.other;
    if (!known(o) && cur_[o] != kAbsent && o != m) {
      --nknown_[o];
    }
  }
  while (trail_size_ > mark) {
    --trail_size_;
    dom_[trail_[trail_size_].marker] = trail_[trail_size_].dom;
  }
  used_[pu / 64] &= ~(std::uint64_t{1} << (pu % 64));
  cur_[m] = kUnknown;
}

bool ScratchIdentifier::rigid_ok(std::size_t marker, const Vec3f& pos) noexcept {
  const int c = cluster_of_[marker];
  if (c < 0) {
    return true;
  }
  const Cluster& cl = model_->clusters[static_cast<std::size_t>(c)];
  std::array<Vec3f, kMaxClusterMembers> obs{};
  std::uint32_t mask = 0;
  int count = 0;
  for (std::size_t i = 0; i < cl.members.size(); ++i) {
    const std::size_t mm = cl.members[i];
    if (mm == marker) {
      obs[i] = pos;
    } else if (known(mm)) {
      obs[i] = pos_of(mm);
    } else {
      continue;
    }
    mask |= 1U << i;
    ++count;
  }
  if (count < 4) {
    return true;  // three points always fit a triangle's mirror image too: nothing to learn
  }
  work_ += static_cast<std::uint32_t>(count) * 8U;
  const dsp::RigidFitResult fit =
      dsp::fit_rigid(cl.layout_mm.data(), obs.data(), cl.members.size(), mask);
  return fit.status != dsp::RigidFitStatus::kOk || fit.rms_residual_mm <= params_.rigid_tol_mm;
}

}  // namespace core::engine
