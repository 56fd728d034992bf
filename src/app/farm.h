// sfftrace farm: one render as many tasks on an engine (Slurm, or processes on this machine):
// tiles of one picture, or batches of a movie's frames, then the job that merges them.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace sfft {

struct CliOptions;

struct FarmCommand {
    std::string engine = "local";  // slurm | local
    int tiles = 0;                 // --tiles N (0: the default, 8)
    int framesPerTask = 1;         // --frames-per-task K
    int jobs = 0;                  // --jobs J: local tasks at once (0: one per core)
    std::string runner;            // --runner parallel|pool ("": GNU parallel if installed)
    bool wait = false, dryRun = false;
    std::vector<std::string> sbatch;  // --sbatch OPTION, each passed to sbatch
    std::string workDir;              // --work-dir (default: beside the image, IMAGE.farm)
    std::vector<std::string> renderArgs;
    bool showHelp = false;
};

// `args` follow the word "farm": farm options first, then SCENE -o IMAGE and render options.
// Throws InputError on a bad command line.
FarmCommand ParseFarmCommandLine(const std::vector<std::string>& args);

std::string FarmUsageText();

// A task of the farm: its command, the files it makes, and the marker that says they are of
// this render.
struct FarmTask {
    std::string name;                   // "tile 3/8", "frames 5-8"
    std::vector<std::string> argv;      // absolute paths throughout
    std::vector<std::string> products;  // the files it leaves when it succeeds
    std::string marker;                 // written, holding `stamp`, once it succeeded
    // The fingerprint of what made the products: the scene's bytes, the options that decide
    // pixels, the movie files' bytes and the task's whole command line (outputs, --mask, --raw).
    std::string stamp;
};

struct FarmPlan {
    std::string workDir;
    std::vector<FarmTask> tasks;
    std::vector<std::string> finish;  // the merge, run once every task succeeded; may be empty
};

// The tasks of a render. `frameCount` is the movie's number of frames (0: not a movie);
// `sfftrace` the command the tasks run. Throws InputError for what cannot be farmed.
FarmPlan PlanFarm(const FarmCommand& command, const CliOptions& cli, int frameCount,
                  const std::string& sfftrace);

// Whether a task's products are all there and from this render: its marker holds its stamp
// (so a run again skips it).
bool TaskDone(const FarmTask& task);

// Runs the plan on its engine, or with --dry-run prints what it would run and runs nothing;
// returns the exit code (with --wait or local: the merge's, or non-zero naming the failing task).
int RunFarm(const FarmCommand& command, const FarmPlan& plan, std::ostream& out, std::ostream& err);

}  // namespace sfft
