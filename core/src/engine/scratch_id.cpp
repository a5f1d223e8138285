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
      nb.tol_lo_mm = c.tol_below_mm(nb.tol_mm);
      nb.tol_hi_mm = c.tol_above_mm(nb.tol_mm);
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
                                          std::int16_t* point_of_marker,
                                          const std::uint8_t* open) noexcept {
  begin(anchor_mm, anchored, points, npoints, allow_fresh, budget, open);
  while (!run(~std::uint32_t{0})) {
  }
  return result(point_of_marker);
}

void ScratchIdentifier::begin(const Vec3f* anchor_mm, const std::uint8_t* anchored,
                              const Vec3f* points, std::size_t npoints, bool allow_fresh,
                              std::uint32_t budget, const std::uint8_t* open) noexcept {
  n_ = model_ == nullptr ? 0 : model_->marker_count;
  depth_ = 0;
  work_ = 0;
  budget_ = budget;
  limit_ = budget;
  final_.fill(-1);
  labeled_total_ = 0;
  cost_total_ = 0.0F;
  best_labeled_ = -1;
  best_cost_ = 0.0F;
  if (n_ == 0 || npoints == 0 || points == nullptr) {
    npts_ = 0;
    stage_ = Stage::kDone;
    return;
  }
  npts_ = std::min(npoints, kMaxPoints);
  for (std::size_t p = 0; p < npts_; ++p) {
    pts_[p] = points[p];
  }
  allow_fresh_ = allow_fresh;
  // The learned ranges count only in a search from scratch: in an anchored one (a candidate
  // track or a group labeled among measured markers) they let the serve's hidden RWRA take
  // RWRB's point at an impact (seed 4) and RFIN RUPA's (seed 19), 11-17 frames each
  // (session 15: the serve +0.008 points, one more seed with a swap > 10 frames).
  ranged_ = anchored == nullptr;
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
  if (!allow_fresh) {
    for (std::size_t m = 0; m < n_; ++m) {
      in_comp_[m] = anchored_[m] == 0 && (open == nullptr || open[m] != 0) ? 1 : 0;
    }
    start_component_search(budget_);
  } else {
    // One connected component of the constraint graph at a time: components share no
    // constraint, so each is labeled on its own (jointly, the seeds of every component would
    // multiply), and its labeling is then fixed like an anchor. Inside a component, a marker
    // whose chain to the labeled ones is broken (an absent marker) may seed again.
    for (std::size_t m = 0; m < n_; ++m) {
      done_[m] = open != nullptr && open[m] == 0 ? 1 : 0;  // left out: unlabeled
    }
    stage_ = Stage::kNextComponent;
  }
}

bool ScratchIdentifier::run(std::uint32_t quantum) noexcept {
  pause_at_ = quantum > ~std::uint32_t{0} - work_ ? ~std::uint32_t{0} : work_ + quantum;
  for (;;) {
    switch (stage_) {
      case Stage::kIdle:
      case Stage::kDone:
        return true;
      case Stage::kNextComponent:
        if (!next_component()) {
          stage_ = Stage::kDone;
          return true;
        }
        break;
      case Stage::kGreedy:
        if (!step_search()) {
          return false;
        }
        // Pass 2: branch and bound with the rest of the budget, bounded by what pass 1 found.
        greedy_ = false;
        max_branch_ = kMaxBranch;
        limit_ = budget_;
        push_frame(0, 0.0F);
        stage_ = Stage::kBranch;
        break;
      case Stage::kBranch:
        if (!step_search()) {
          return false;
        }
        budget_ = saved_budget_;
        if (allow_fresh_) {
          finish_component();
          stage_ = Stage::kNextComponent;
        } else {
          for (std::size_t m = 0; m < n_; ++m) {
            final_[m] = best_[m];
          }
          labeled_total_ = std::max(best_labeled_, 0);
          cost_total_ = best_cost_;
          stage_ = Stage::kDone;
          return true;
        }
        break;
    }
  }
}

ScratchResult ScratchIdentifier::result(std::int16_t* point_of_marker) const noexcept {
  ScratchResult res;
  for (std::size_t m = 0; m < n_; ++m) {
    point_of_marker[m] = stage_ == Stage::kDone ? final_[m] : std::int16_t{-1};
  }
  if (stage_ != Stage::kDone || npts_ == 0) {
    return res;
  }
  res.labeled = labeled_total_;
  res.cost = cost_total_;
  res.work = work_;
  res.budget_exhausted = work_ >= budget_;
  return res;
}

bool ScratchIdentifier::next_component() noexcept {
  int root = -1;
  std::size_t most = 0;
  int open_markers = 0;
  for (std::size_t m = 0; m < n_; ++m) {
    if (anchored_[m] != 0 || done_[m] != 0) {
      continue;
    }
    ++open_markers;
    if (root < 0 || adj_[m].size() > most) {
      most = adj_[m].size();
      root = static_cast<int>(m);
    }
  }
  if (root < 0 || work_ >= budget_) {
    return false;
  }
  in_comp_.fill(0);
  std::size_t size = 0;
  std::size_t head = 0;
  queue_[size++] = static_cast<std::uint8_t>(root);
  in_comp_[static_cast<std::size_t>(root)] = 1;
  while (head < size) {
    const std::size_t m = queue_[head++];
    for (const Neighbor& nb : adj_[m]) {
      if (in_comp_[nb.other] == 0 && anchored_[nb.other] == 0 && done_[nb.other] == 0) {
        in_comp_[nb.other] = 1;
        queue_[size++] = nb.other;
      }
    }
  }
  comp_size_ = size;
  // The component's share of the budget, by size.
  const std::uint32_t left = budget_ - work_;
  const auto share = static_cast<std::uint32_t>(static_cast<std::uint64_t>(left) * size /
                                                static_cast<std::uint64_t>(open_markers));
  start_component_search(work_ + std::max<std::uint32_t>(share, 1U));
  return true;
}

void ScratchIdentifier::finish_component() noexcept {
  int fixed = 0;
  for (std::size_t k = 0; k < comp_size_; ++k) {
    const std::size_t m = queue_[k];
    done_[m] = 1;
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
  labeled_total_ += fixed;
  cost_total_ += fixed > 0 ? best_cost_ : 0.0F;
}

void ScratchIdentifier::start_component_search(std::uint32_t limit) noexcept {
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
  // and on clean data it already finds the complete labeling. Pass 2 (run()): branch and
  // bound with the rest of the budget, bounded by what pass 1 found.
  saved_budget_ = budget_;
  budget_ = std::min(budget_, limit);
  limit_ = budget_;
  greedy_ = true;
  max_branch_ = 1;
  depth_ = 0;
  push_frame(0, 0.0F);
  stage_ = Stage::kGreedy;
}

void ScratchIdentifier::push_frame(int labeled, float cost) noexcept {
  Frame& f = stack_[depth_++];
  f.labeled = labeled;
  f.cost = cost;
  f.phase = Phase::kEnter;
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
      if (std::fabs(nb.misfit(dist, ranged_)) > 1.0F) {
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
    const float e = nb.misfit((pts_[p] - pos_of(nb.other)).norm(), ranged_);
    r2 += e * e;
  }
  work_ += static_cast<std::uint32_t>(adj_[m].size());
  return r2;
}

bool ScratchIdentifier::step_search() noexcept {
  // The recursive search of the earlier version, one frame per level: kEnter is the call,
  // kLoop the loop over the values, kAfterTry the return from a value's subtree (its undo),
  // kAfterAbsent the return from the "absent" subtree. It pauses only where nothing has been
  // changed yet in the current phase, so a resumed run takes the same decisions.
  while (depth_ > 0) {
    Frame& f = stack_[depth_ - 1];
    switch (f.phase) {
      case Phase::kEnter: {
        if (work_ >= pause_at_) {
          return false;
        }
        // Every partial labeling is a solution (the open markers absent): keep the best so
        // far, so that an exhausted budget still returns the deepest consistent labeling.
        if (f.labeled > best_labeled_ || (f.labeled == best_labeled_ && f.cost < best_cost_)) {
          best_labeled_ = f.labeled;
          best_cost_ = f.cost;
          for (std::size_t m = 0; m < n_; ++m) {
            best_[m] = cur_[m] >= 0 ? cur_[m] : std::int16_t{-1};
          }
        }
        if (work_ >= budget_ || work_ >= limit_ || best_labeled_ >= full_) {
          --depth_;
          break;
        }
        // Bound: every open marker with a candidate left could still be labeled.
        int ub = f.labeled;
        for (std::size_t m = 0; m < n_; ++m) {
          if (in_comp_[m] != 0 && cur_[m] == kUnknown && anchored_[m] == 0 &&
              (allow_fresh_ || nknown_[m] > 0) && available(m) > 0) {
            ++ub;
          }
        }
        if (ub < best_labeled_ || (ub == best_labeled_ && f.cost >= best_cost_)) {
          --depth_;
          break;
        }
        bool seed = false;
        const int mi = pick(&seed);
        if (mi < 0) {
          --depth_;
          break;
        }
        const auto m = static_cast<std::size_t>(mi);
        // Candidates cheapest first.
        std::size_t nc = 0;
        for (std::size_t w = 0; w < kWords; ++w) {
          std::uint64_t bits = dom_[m][w] & ~used_[w];
          while (bits != 0U) {
            const int b = std::countr_zero(bits);
            bits &= bits - 1U;
            const std::size_t p = w * 64 + static_cast<std::size_t>(b);
            const float r2 = seed ? 0.0F : residual(m, p);
            std::size_t k = nc++;
            while (k > 0 && f.cc[k - 1] > r2) {
              f.cand[k] = f.cand[k - 1];
              f.cc[k] = f.cc[k - 1];
              --k;
            }
            f.cand[k] = static_cast<std::int16_t>(p);
            f.cc[k] = r2;
          }
        }
        f.m = static_cast<std::int16_t>(m);
        f.seed = seed;
        f.nc = static_cast<std::uint16_t>(nc);
        f.tries = static_cast<std::uint16_t>(seed ? nc : std::min(nc, max_branch_));
        f.outer_limit = limit_;
        f.k = 0;
        f.phase = Phase::kLoop;
        break;
      }
      case Phase::kLoop: {
        if (work_ >= pause_at_) {
          return false;
        }
        const auto m = static_cast<std::size_t>(f.m);
        bool pushed = false;
        while (f.k < f.tries) {
          if (work_ >= budget_ || work_ >= f.outer_limit) {
            f.k = f.tries;  // out of work: on to "absent"
            break;
          }
          const auto p = static_cast<std::size_t>(f.cand[f.k]);
          if (!rigid_ok(m, pts_[p])) {
            ++f.k;
            continue;
          }
          if (f.seed) {
            // Each seed point gets its share of what is left, so that a bad first seed cannot
            // spend the whole budget.
            const std::uint32_t left = std::min(budget_, f.outer_limit) - work_;
            limit_ = work_ + left / static_cast<std::uint32_t>(f.tries - f.k);
          }
          // Label m with p: forward checking narrows its unknown neighbours' domains.
          f.trail_mark = trail_size_;
          cur_[m] = f.cand[f.k];
          used_[p / 64] |= std::uint64_t{1} << (p % 64);
          for (const Neighbor& nb : adj_[m]) {
            const std::size_t o = nb.other;
            if (known(o) || cur_[o] == kAbsent) {
              continue;
            }
            if (trail_size_ < kTrail) {
              trail_[trail_size_].marker = static_cast<std::uint8_t>(o);
              trail_[trail_size_].dom = dom_[o];
              ++trail_size_;
              narrow(o, nb, pts_[p]);
            }
            ++nknown_[o];
          }
          f.phase = Phase::kAfterTry;
          const int labeled = f.labeled + 1;
          const float cost = f.cost + f.cc[f.k];
          push_frame(labeled, cost);  // f may not be used after this
          pushed = true;
          break;
        }
        if (pushed) {
          break;
        }
        if (greedy_ && f.tries > 0 && !f.seed) {
          --depth_;  // first pass: one descent per seed
          break;
        }
        // Absent (occluded, or a candidate that belongs to nobody).
        cur_[m] = kAbsent;
        f.phase = Phase::kAfterAbsent;
        const int labeled = f.labeled;
        const float cost = f.cost;
        push_frame(labeled, cost);
        break;
      }
      case Phase::kAfterTry: {
        const auto m = static_cast<std::size_t>(f.m);
        const auto p = static_cast<std::size_t>(f.cand[f.k]);
        for (const Neighbor& nb : adj_[m]) {
          const std::size_t o = nb.other;
          if (!known(o) && cur_[o] != kAbsent && o != m) {
            --nknown_[o];
          }
        }
        while (trail_size_ > f.trail_mark) {
          --trail_size_;
          dom_[trail_[trail_size_].marker] = trail_[trail_size_].dom;
        }
        used_[p / 64] &= ~(std::uint64_t{1} << (p % 64));
        cur_[m] = kUnknown;
        limit_ = f.outer_limit;
        ++f.k;
        f.phase = Phase::kLoop;
        break;
      }
      case Phase::kAfterAbsent:
        cur_[static_cast<std::size_t>(f.m)] = kUnknown;
        --depth_;
        break;
    }
  }
  return true;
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
