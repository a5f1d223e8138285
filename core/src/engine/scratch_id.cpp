#include "core/engine/scratch_id.hpp"

#include <algorithm>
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
  // Keep each marker's tightest constraints (smallest std first).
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
  cluster_of_.fill(-1);
  member_index_.fill(-1);
  for (std::size_t c = 0; c < model->clusters.size(); ++c) {
    for (std::size_t i = 0; i < model->clusters[c].members.size(); ++i) {
      cluster_of_[model->clusters[c].members[i]] = static_cast<std::int8_t>(c);
      member_index_[model->clusters[c].members[i]] = static_cast<std::int8_t>(i);
    }
  }
  return Status::kOk;
}

ScratchResult ScratchIdentifier::identify(const Vec3f* anchor_mm, const std::uint8_t* anchored,
                                          const Vec3f* points, std::size_t npoints,
                                          bool allow_fresh, std::uint32_t budget,
                                          std::int16_t* point_of_marker) noexcept {
  ScratchResult res;
  const std::size_t n = model_ == nullptr ? 0 : model_->marker_count;
  for (std::size_t m = 0; m < n; ++m) {
    point_of_marker[m] = -1;
  }
  if (n == 0 || npoints == 0) {
    return res;
  }
  pts_ = points;
  npts_ = std::min(npoints, kMaxPoints);
  allow_fresh_ = allow_fresh;
  for (std::size_t m = 0; m < n; ++m) {
    anchored_[m] = anchored != nullptr ? anchored[m] : 0;
    if (anchored_[m] != 0) {
      anchor_[m] = anchor_mm[m];
    }
    cur_[m] = -1;
    best_[m] = -1;
  }
  std::fill(used_.begin(), used_.begin() + static_cast<std::ptrdiff_t>(npts_), 0);
  free_count_ = static_cast<int>(npts_);

  // Breadth-first order from the anchors, then from the most connected unreached marker.
  std::array<std::uint8_t, kMaxMarkers> seen{};
  fresh_.fill(0);
  order_size_ = 0;
  std::size_t head = 0;
  for (std::size_t m = 0; m < n; ++m) {
    seen[m] = anchored_[m];
  }
  auto expand_from = [&](std::size_t m) {
    for (const Neighbor& nb : adj_[m]) {
      if (seen[nb.other] == 0) {
        seen[nb.other] = 1;
        order_[order_size_++] = nb.other;
      }
    }
  };
  for (std::size_t m = 0; m < n; ++m) {
    if (anchored_[m] != 0) {
      expand_from(m);
    }
  }
  for (;;) {
    while (head < order_size_) {
      expand_from(order_[head++]);
    }
    if (!allow_fresh) {
      break;
    }
    std::size_t start = n;
    std::size_t most = 0;
    for (std::size_t m = 0; m < n; ++m) {
      if (seen[m] == 0 && adj_[m].size() > most) {
        most = adj_[m].size();
        start = m;
      }
    }
    if (start == n) {
      break;
    }
    seen[start] = 1;
    fresh_[order_size_] = 1;
    order_[order_size_++] = static_cast<std::uint8_t>(start);
  }

  best_labeled_ = -1;
  best_cost_ = 0.0F;
  work_ = 0;
  budget_ = budget;
  stop_ = false;
  search();
  res.labeled = std::max(best_labeled_, 0);
  res.cost = best_cost_;
  res.work = work_;
  res.budget_exhausted = work_ >= budget_;
  for (std::size_t m = 0; m < n; ++m) {
    point_of_marker[m] = best_[m];
  }
  return res;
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

int ScratchIdentifier::best_candidate(std::size_t m, float* r2_out) noexcept {
  int best = -1;
  float best_r2 = 0.0F;
  for (std::size_t p = 0; p < npts_; ++p) {
    if (used_[p] != 0) {
      continue;
    }
    float r2 = 0.0F;
    bool ok = true;
    bool any = false;
    for (const Neighbor& nb : adj_[m]) {
      if (!known(nb.other)) {
        continue;
      }
      any = true;
      ++work_;
      const float d = (pts_[p] - pos_of(nb.other)).norm();
      const float r = (d - nb.mean_mm) / nb.tol_mm;
      if (r > 1.0F || r < -1.0F) {
        ok = false;
        break;
      }
      r2 += r * r;
    }
    if (!ok || !any || (best >= 0 && r2 >= best_r2)) {
      continue;
    }
    if (!rigid_ok(m, pts_[p])) {
      continue;
    }
    best = static_cast<int>(p);
    best_r2 = r2;
  }
  *r2_out = best_r2;
  return best;
}

void ScratchIdentifier::greedy(std::size_t d0, std::size_t d1, int* labeled, float* cost) noexcept {
  for (std::size_t d = d0; d < d1; ++d) {
    const std::size_t m = order_[d];
    float r2 = 0.0F;
    const int p = best_candidate(m, &r2);
    if (p >= 0) {
      cur_[m] = static_cast<std::int16_t>(p);
      used_[static_cast<std::size_t>(p)] = 1;
      ++*labeled;
      *cost += r2;
    }
  }
}

void ScratchIdentifier::undo(std::size_t d0, std::size_t d1) noexcept {
  for (std::size_t d = d0; d < d1; ++d) {
    const std::size_t m = order_[d];
    if (cur_[m] >= 0) {
      used_[static_cast<std::size_t>(cur_[m])] = 0;
      cur_[m] = -1;
    }
  }
}

// Component by component (breadth-first order): a component anchored to known markers is
// labeled greedily (best consistent candidate per marker); a fresh component tries every free
// point for its first marker and keeps the start whose greedy labeling is the largest (then
// cheapest). Cost per fresh component: points x markers x neighbours distance checks.
void ScratchIdentifier::search() noexcept {
  int total = 0;
  float total_cost = 0.0F;
  std::size_t d = 0;
  while (d < order_size_) {
    std::size_t e = d + 1;
    while (e < order_size_ && fresh_[e] == 0) {
      ++e;
    }
    if (fresh_[d] == 0 || !allow_fresh_) {
      greedy(d, e, &total, &total_cost);
      d = e;
      continue;
    }
    const std::size_t m0 = order_[d];
    int best_l = 0;
    float best_c = 0.0F;
    int best_p = -1;
    for (std::size_t p = 0; p < npts_ && work_ < budget_; ++p) {
      if (used_[p] != 0) {
        continue;
      }
      ++work_;
      if (!rigid_ok(m0, pts_[p])) {
        continue;
      }
      cur_[m0] = static_cast<std::int16_t>(p);
      used_[p] = 1;
      int l = 1;
      float c = 0.0F;
      greedy(d + 1, e, &l, &c);
      if (l > best_l || (l == best_l && c < best_c)) {
        best_l = l;
        best_c = c;
        best_p = static_cast<int>(p);
        for (std::size_t k = d; k < e; ++k) {
          best_[order_[k]] = cur_[order_[k]];
        }
      }
      undo(d + 1, e);
      used_[p] = 0;
      cur_[m0] = -1;
    }
    if (best_p >= 0 && best_l >= 3) {
      for (std::size_t k = d; k < e; ++k) {
        cur_[order_[k]] = best_[order_[k]];
        if (cur_[order_[k]] >= 0) {
          used_[static_cast<std::size_t>(cur_[order_[k]])] = 1;
        }
      }
      total += best_l;
      total_cost += best_c;
    }
    d = e;
  }
  best_labeled_ = total;
  best_cost_ = total_cost;
  for (std::size_t k = 0; k < order_size_; ++k) {
    best_[order_[k]] = cur_[order_[k]];
  }
}

void ScratchIdentifier::dfs(std::size_t depth, int labeled, float cost) noexcept {
  if (stop_) {
    return;
  }
  const int remaining = static_cast<int>(order_size_ - depth);
  const int free_pts = free_count_;
  const int bound = labeled + std::min(remaining, free_pts);
  if (bound < best_labeled_ || (bound == best_labeled_ && cost >= best_cost_)) {
    return;
  }
  if (depth == order_size_ || free_pts == 0) {
    if (labeled > best_labeled_ || (labeled == best_labeled_ && cost < best_cost_)) {
      best_labeled_ = labeled;
      best_cost_ = cost;
      for (std::size_t k = 0; k < order_size_; ++k) {
        best_[order_[k]] = cur_[order_[k]];
      }
      if (labeled == static_cast<int>(order_size_) || free_pts == 0) {
        // Nothing can beat it on the count; a lower cost could, but the budget is better spent
        // elsewhere: the first complete labeling is accepted.
        stop_ = depth == order_size_ && labeled == static_cast<int>(order_size_);
      }
    }
    return;
  }
  if (work_ >= budget_) {
    stop_ = true;
    return;
  }
  const std::size_t m = order_[depth];
  bool any_known = false;
  for (const Neighbor& nb : adj_[m]) {
    if (known(nb.other)) {
      any_known = true;
      break;
    }
  }
  if (!any_known) {
    if (allow_fresh_) {
      for (std::size_t p = 0; p < npts_ && !stop_; ++p) {
        if (used_[p] != 0) {
          continue;
        }
        ++work_;
        if (!rigid_ok(m, pts_[p])) {
          continue;
        }
        used_[p] = 1;
        --free_count_;
        cur_[m] = static_cast<std::int16_t>(p);
        dfs(depth + 1, labeled + 1, cost);
        cur_[m] = -1;
        used_[p] = 0;
        ++free_count_;
      }
    }
    dfs(depth + 1, labeled, cost);
    return;
  }
  // Candidates consistent with every known neighbour, best kMaxBranch by residual.
  std::array<std::int16_t, kMaxBranch> cand{};
  std::array<float, kMaxBranch> cand_cost{};
  std::size_t nc = 0;
  for (std::size_t p = 0; p < npts_; ++p) {
    if (used_[p] != 0) {
      continue;
    }
    float r2 = 0.0F;
    bool ok = true;
    for (const Neighbor& nb : adj_[m]) {
      if (!known(nb.other)) {
        continue;
      }
      ++work_;
      const float d = (pts_[p] - pos_of(nb.other)).norm();
      const float r = (d - nb.mean_mm) / nb.tol_mm;
      if (r > 1.0F || r < -1.0F) {
        ok = false;
        break;
      }
      r2 += r * r;
    }
    if (!ok) {
      continue;
    }
    if (nc < kMaxBranch) {
      cand[nc] = static_cast<std::int16_t>(p);
      cand_cost[nc] = r2;
      ++nc;
    } else {
      std::size_t worst = 0;
      for (std::size_t k = 1; k < nc; ++k) {
        if (cand_cost[k] > cand_cost[worst]) {
          worst = k;
        }
      }
      if (r2 < cand_cost[worst]) {
        cand[worst] = static_cast<std::int16_t>(p);
        cand_cost[worst] = r2;
      }
    }
  }
  // Insertion sort by residual.
  for (std::size_t i = 1; i < nc; ++i) {
    for (std::size_t j = i; j > 0 && cand_cost[j] < cand_cost[j - 1]; --j) {
      std::swap(cand_cost[j], cand_cost[j - 1]);
      std::swap(cand[j], cand[j - 1]);
    }
  }
  for (std::size_t k = 0; k < nc && !stop_; ++k) {
    const auto p = static_cast<std::size_t>(cand[k]);
    if (!rigid_ok(m, pts_[p])) {
      continue;
    }
    used_[p] = 1;
    --free_count_;
    cur_[m] = cand[k];
    dfs(depth + 1, labeled + 1, cost + cand_cost[k]);
    cur_[m] = -1;
    used_[p] = 0;
    ++free_count_;
  }
  dfs(depth + 1, labeled, cost);
}

}  // namespace core::engine
