#include "sigmad/learn/packed_record.h"

#include "sigmad/error.h"

namespace sigmad {

void RecordWriter::Errors(const TrajectoryErrors& errors) {
  Scalar(errors.rmse_t);
  Scalar(errors.rmse_t_axis);
  Scalar(errors.rmse_r);
}

void RecordWriter::Vector(const Eigen::VectorXd& vector) {
  Scalar(static_cast<double>(vector.size()));
  record_->insert(record_->end(), vector.data(), vector.data() + vector.size());
}

void RecordWriter::Matrix(const Eigen::MatrixXd& matrix) {
  Scalar(static_cast<double>(matrix.rows()));
  Scalar(static_cast<double>(matrix.cols()));
  record_->insert(record_->end(), matrix.data(), matrix.data() + matrix.size());
}

double RecordReader::Scalar() {
  if (next_ >= record_.size()) {
    throw Error(ErrorCode::kInternal, "a trajectory record ended early");
  }
  return record_[next_++];
}

Eigen::Index RecordReader::Size() {
  const double size = Scalar();
  if (!(size >= 0.0) || size > static_cast<double>(record_.size() - next_)) {
    throw Error(ErrorCode::kInternal, "a trajectory record is malformed");
  }
  return static_cast<Eigen::Index>(size);
}

TrajectoryErrors RecordReader::Errors() {
  TrajectoryErrors errors;
  errors.rmse_t = Scalar();
  errors.rmse_t_axis = Scalar();
  errors.rmse_r = Scalar();
  return errors;
}

Eigen::VectorXd RecordReader::Vector() {
  const Eigen::Index n = Size();
  Eigen::VectorXd vector =
      Eigen::Map<const Eigen::VectorXd>(record_.data() + next_, n);
  next_ += static_cast<std::size_t>(n);
  return vector;
}

Eigen::MatrixXd RecordReader::Matrix() {
  const Eigen::Index rows = Size();
  const Eigen::Index cols = Size();
  if (static_cast<std::size_t>(rows * cols) > record_.size() - next_) {
    throw Error(ErrorCode::kInternal, "a trajectory record is malformed");
  }
  Eigen::MatrixXd matrix =
      Eigen::Map<const Eigen::MatrixXd>(record_.data() + next_, rows, cols);
  next_ += static_cast<std::size_t>(rows * cols);
  return matrix;
}

}  // namespace sigmad
