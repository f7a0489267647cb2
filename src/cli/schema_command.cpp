// `needlebench schema --markdown`: the key reference of experiment files, generated from the
// schema (description/schema.hpp) for this binary's executor registry; experiments/README.md
// holds it between its schema markers (scripts/update_schema_doc, checked by a test).
#include <cstdio>

#include "cli/commands.hpp"
#include "description/schema.hpp"
#include "util/error.hpp"

namespace needlebench::cli {

void addSchemaCommand(CLI::App& app, const execution::ExecutorRegistry& registry) {
  auto* schema = app.add_subcommand(
      "schema", "Print the reference of every experiment-file key (type, default, unit, range)");
  auto markdown = std::make_shared<bool>(false);
  schema->add_flag("--markdown", *markdown,
                   "As the Markdown table of experiments/README.md (the only format so far)");
  schema->callback([markdown, &registry] {
    if (!*markdown) throw util::InputError("schema: give --markdown");
    std::fputs(description::schemaMarkdown(registry).c_str(), stdout);
  });
}

}  // namespace needlebench::cli
