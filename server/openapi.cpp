// The OpenAPI 3 description of the REST API (rest_api.h): kept beside the routes it
// describes; tests check that every route is documented.
#include "server/rest_api.h"

namespace flexlab {

namespace {

using nlohmann::json;

json query_param(const char* name, const char* description, bool required, const char* type = "string") {
  return {{"name", name}, {"in", "query"}, {"required", required}, {"description", description},
          {"schema", {{"type", type}}}};
}

json responses(const char* ok, const char* content = "application/json") {
  return {{"200", {{"description", ok}, {"content", {{content, json::object()}}}}},
          {"400", {{"description", "bad request: {error, field, detail}"},
                   {"content", {{"application/json", {{"schema", {{"$ref", "#/components/schemas/Error"}}}}}}}}},
          {"404", {{"description", "unknown mechanism or route"}}}};
}

}  // namespace

json openapi_document() {
  const json format = query_param("format", "json (default) or csv", false);
  const json mech = query_param("mechanism", "mechanism name, e.g. lshape (config/mechanisms/<name>.json)", true);
  const json q = query_param("q", "joint angles [deg], comma-separated, one per joint", true);
  return {
      {"openapi", "3.0.3"},
      {"info", {{"title", "FlexLab"}, {"version", kFlexlabVersion},
                {"description", "Flexible mechatronic systems lab: mechanisms, linear models, modes. SI units."}}},
      {"paths",
       {{"/api/health", {{"get", {{"summary", "liveness"}, {"responses", responses("{status: ok}")}}}}},
        {"/api/version", {{"get", {{"summary", "server and protocol version"}, {"responses", responses("{name, version, protocol}")}}}}},
        {"/api/openapi.json", {{"get", {{"summary", "this document"}, {"responses", responses("OpenAPI 3")}}}}},
        {"/api/mechanisms", {{"get", {{"summary", "the mechanisms in the config directory"},
                                      {"responses", responses("[{name, description, joints, states}]")}}}}},
        {"/api/mechanisms/{name}",
         {{"get", {{"summary", "one mechanism's config and state labels"},
                   {"parameters", json::array({{{"name", "name"}, {"in", "path"}, {"required", true},
                                                {"schema", {{"type", "string"}}}}})},
                   {"responses", responses("{name, config, state_labels, joints, tip_node}")}}}}},
        {"/api/linearize",
         {{"get", {{"summary", "linear model F, G, H, D and the equilibrium at q (thesis eqs. 2-24…2-33)"},
                   {"parameters", json::array({mech, q,
                                               query_param("outputs", "output state labels, comma-separated (default: full state)", false),
                                               format})},
                   {"responses", responses("the model as JSON, or CSV blocks F, G, H, D, x_e, v_e")}}}}},
        {"/api/modes",
         {{"get", {{"summary", "eigenvalues, frequencies, damping and mode shapes at q"},
                   {"parameters", json::array({mech, q, query_param("count", "how many modes (default all)", false, "integer"),
                                               format})},
                   {"responses", responses("modes as JSON or CSV")}}}}},
        {"/api/runs",
         {{"post", {{"summary", "queue a scripted run: an experiment JSON as in config/experiments/ (202 {id, state, href}; 429 when the queue is full)"},
                    {"requestBody", {{"required", true}, {"content", {{"application/json", json::object()}}}}},
                    {"responses", {{"202", {{"description", "queued"}}}, {"400", {{"description", "bad experiment: {error, field, detail}"}}},
                                   {"429", {{"description", "too many runs waiting"}}}}}}},
          {"get", {{"summary", "every run's id, state, name"}, {"responses", responses("[{id, state, name, runs}]")}}}}},
        {"/api/runs/{id}",
         {{"get", {{"summary", "a run's state and summary, or with format=csv&run=<label> one run's samples"},
                   {"parameters", json::array({{{"name", "id"}, {"in", "path"}, {"required", true}, {"schema", {{"type", "string"}}}},
                                               format, query_param("run", "run label (with format=csv), e.g. nonlinear", false)})},
                   {"responses", responses("{id, state, name, runs, summary} or CSV")}}}}}}},
      {"components",
       {{"schemas",
         {{"Error", {{"type", "object"},
                     {"properties", {{"error", {{"type", "string"}}}, {"field", {{"type", "string"}}},
                                     {"detail", {{"type", "string"}}}}}}}}}}}};
}

}  // namespace flexlab
