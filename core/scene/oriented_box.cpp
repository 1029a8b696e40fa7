#include "scene/oriented_box.h"

#include <Eigen/Dense>
#include <cmath>

#include "base/error.h"

namespace parallax {

nlohmann::json OrientedBox::toJson() const {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({axes(i, 0), axes(i, 1), axes(i, 2)});
  return {{"centre", {centre.x(), centre.y(), centre.z()}}, {"size", {size.x(), size.y(), size.z()}}, {"axes", rows}};
}

OrientedBox OrientedBox::fromJson(const nlohmann::json& j, const std::string& where) {
  OrientedBox b;
  try {
    for (int k = 0; k < 3; ++k) {
      b.centre(k) = j.at("centre").at(k).get<double>();
      b.size(k) = j.at("size").at(k).get<double>();
    }
    if (j.contains("axes"))
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) b.axes(i, k) = j.at("axes").at(i).at(k).get<double>();
  } catch (const nlohmann::json::exception&) {
    throw Error(where, "a box needs \"centre\" and \"size\" (three numbers each) and, optionally, \"axes\" (three rows of three)");
  }
  if (!(b.size.minCoeff() > 0) || !b.size.allFinite() || !b.centre.allFinite())
    throw Error(where, "the box's size must be three positive numbers");
  if (!((b.axes * b.axes.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-3) || !(b.axes.determinant() > 0))
    throw Error(where, "the box's axes must be a rotation (three orthonormal rows, right-handed)");
  return b;
}

}  // namespace parallax
