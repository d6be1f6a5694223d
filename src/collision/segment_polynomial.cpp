#include "needle/collision/segment_polynomial.hpp"

#include <stdexcept>

namespace needle {

SegmentPolynomial SegmentPolynomial::FromSegment(const PolynomialSegment& segment) {
  if (segment.coefficients().cols() > kMaxSegmentCoefficients) {
    throw std::invalid_argument("SegmentPolynomial: degree above the septic capacity");
  }
  SegmentPolynomial out;
  out.coefficients = segment.coefficients();
  out.duration_s = segment.duration();
  return out;
}

PolynomialSegment SegmentPolynomial::ToSegment(SegmentType type,
                                               std::size_t corridor_index) const {
  return PolynomialSegment(Eigen::Matrix3Xd(coefficients), duration_s, type, corridor_index);
}

PolynomialSegment SegmentPolynomial::ToSegment(SegmentType type) const {
  return PolynomialSegment(Eigen::Matrix3Xd(coefficients), duration_s, type);
}

}  // namespace needle
