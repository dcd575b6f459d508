#pragma once
// Tendril's public C++ API (namespace tendril::api): scenes, the compiled Model, States, the
// tasks, batches and sweeps. Link Tendril::tendril (find_package(Tendril)). docs/embedding.md.
#include "tendril/batch.hpp"
#include "tendril/error.hpp"
#include "tendril/model.hpp"
#include "tendril/scene.hpp"
#include "tendril/stages.hpp"
#include "tendril/tasks.hpp"
