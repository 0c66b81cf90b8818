// Reading the model that Python's pinocchio.Model.saveToString wrote (a Boost text
// archive, whose doubles round-trip exactly).

#include <pinocchio/serialization.hpp>

#include "core.hpp"

void plq::load_model(Model & model, const std::string & text)
{
  model.loadFromString(text);
}
