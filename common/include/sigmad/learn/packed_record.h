// A trajectory's results flattened to doubles for a TrajectoryExchange, and
// read back exactly (the bits of every double survive).
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "sigmad/data/trajectory_metrics.h"
#include "sigmad/learn/trajectory_exchange.h"

namespace sigmad {

class RecordWriter {
 public:
  explicit RecordWriter(TrajectoryRecord* record) : record_(record) {}
  void Scalar(double value) { record_->push_back(value); }
  void Errors(const TrajectoryErrors& errors);
  void Vector(const Eigen::VectorXd& vector);
  void Matrix(const Eigen::MatrixXd& matrix);

 private:
  TrajectoryRecord* record_;
};

// Reads in the order written; throws InternalError past the end.
class RecordReader {
 public:
  explicit RecordReader(const TrajectoryRecord& record) : record_(record) {}
  double Scalar();
  TrajectoryErrors Errors();
  Eigen::VectorXd Vector();
  Eigen::MatrixXd Matrix();

 private:
  Eigen::Index Size();

  const TrajectoryRecord& record_;
  std::size_t next_ = 0;
};

}  // namespace sigmad
