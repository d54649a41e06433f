// The job a learn.start asks for, and how its job log's first record keeps
// it: {"params": the request's params, "train": dataset, "test": dataset},
// so that a restart rebuilds the same job (recovery.h).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "job_runner.h"
#include "sigmad/proto/messages.h"

namespace sigmad::server {

// The job without its streams. Throws InvalidArgumentError.
std::shared_ptr<JobSpec> JobSpecFromParams(LearnStartParams p);

// What the job's log keeps of it (its streams as datasets).
nlohmann::json StoredJobSpec(const nlohmann::json& params, const JobSpec& spec);

// The job of a stored spec record; `name` (the job's id) names its
// datasets in errors. Throws.
std::shared_ptr<JobSpec> JobSpecFromStored(const nlohmann::json& record,
                                           const std::string& name);

}  // namespace sigmad::server
