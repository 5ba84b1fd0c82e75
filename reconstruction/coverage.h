// How much of a shape the cloud covers: the share of the shape's vertices with a cloud point
// near them. Unlike ICP's fitness (the cloud's points near the shape), points off the stick
// (the player, the puck) do not raise it, so it can choose between shapes a cloud holding the
// player is fitted to. CPU on both backends: a few thousand queries of one k-d tree.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "geometry/types.h"

namespace sb {

class CloudCoverage {
 public:
  explicit CloudCoverage(std::vector<Vec3> cloud);  // the tree is built once per cloud
  ~CloudCoverage();
  CloudCoverage(const CloudCoverage&) = delete;
  CloudCoverage& operator=(const CloudCoverage&) = delete;

  // The rigid move of `shape` that the cloud covers best, from where it is: each of `vertices`
  // paired with its nearest cloud point within a reach that shrinks from the first of `reaches`
  // to the last, a least-squares fit of the pairs per reach. Returns the move, how many of
  // `vertices` are then covered within the last reach r, and a score that grows smoothly as
  // they come nearer: the sum of 1 - (d/r)^2 over those within r, so that two shapes a little
  // apart are told apart by more than the few vertices crossing r.
  struct Fit {
    RigidPose pose;
    std::size_t covered = 0;
    double score = 0;
  };
  // With `no_roll_about` (a direction of `shape`, e.g. its shaft's), each round keeps only the
  // turn of that direction the rigid fit makes, not the fit's roll about it.
  Fit fit(const std::vector<Vec3>& shape, const std::vector<std::int32_t>& vertices, const std::vector<double>& reaches,
          const Vec3* no_roll_about = nullptr) const;

  // How many of `vertices` of `shape`, where it is, have a cloud point within `reach`.
  std::size_t covered(const std::vector<Vec3>& shape, const std::vector<std::int32_t>& vertices, double reach) const;

 private:
  // The nearest cloud point and its squared distance; none (null) beyond reach.
  std::pair<const Vec3*, double> nearest_within(const Vec3& p, double reach) const;

  struct Tree;
  std::vector<Vec3> cloud_;
  std::unique_ptr<Tree> tree_;
};

}  // namespace sb
