#include "app/farm.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <thread>
#include <utility>

#include "app/cli.h"
#include "app/tiles.h"
#include "util/error.h"
#include "util/subprocess.h"
#include "util/text_file.h"

namespace sfft {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void Bad(const std::string& message) {
    throw InputError("sfftrace farm: " + message);
}

// The files a command line names, in a fixed order.
std::vector<std::string> FilesNamed(const CliOptions& cli) {
    return {cli.scene,     cli.output,     cli.maskOutput, cli.rawOutput,
            cli.movie.eye, cli.movie.look, cli.movie.up,   cli.movie.angles};
}

// Whether the command line `args` names the files `want` (in FilesNamed's order).
bool NamesFiles(const std::vector<std::string>& args, const std::vector<std::string>& want) {
    try {
        return FilesNamed(ParseCommandLine(args)) == want;
    } catch (const InputError&) {
        return false;
    }
}

// The render options with every file they name made absolute, so that the tasks name the same
// files wherever they start. A word is rewritten only where the command line's own parser then
// reads the absolute name in that file's place (the scene and image words, B<file>,
// Me<file>, --mask=FILE, the word after --mask ...): no grammar is repeated here. A name that
// no word gives that way (a folder with a % in it, which would make an image name numbered)
// stays relative, and the job scripts' cd keeps it meaning the same file.
std::vector<std::string> WithAbsoluteFiles(std::vector<std::string> args, const CliOptions& cli) {
    std::vector<std::string> want = FilesNamed(cli);
    for (std::string& file : want) {
        const std::string name = file;
        if (name.empty() || name == "-" || fs::path(name).is_absolute()) continue;
        file = fs::absolute(name).string();
        bool rewritten = false;
        for (size_t i = args.size(); i-- > 0 && !rewritten;) {
            const std::string& word = args[i];
            if (word.size() < name.size() ||
                word.compare(word.size() - name.size(), name.size(), name) != 0)
                continue;
            std::vector<std::string> candidate = args;
            candidate[i] = word.substr(0, word.size() - name.size()) + file;
            rewritten = NamesFiles(candidate, want);
            if (rewritten) args = std::move(candidate);
        }
        if (!rewritten) file = name;
    }
    return args;
}

// The work folder beside the image, named after it; a movie's numbered image name without its
// frame number field (frame%03d.png: frame.png.farm).
std::string DefaultWorkDir(const CliOptions& cli) {
    if (!cli.numberedFrames) return cli.output + ".farm";
    std::string name;
    for (size_t i = 0; i < cli.output.size(); ++i) {
        if (cli.output[i] != '%')
            name += cli.output[i];
        else if (cli.output[i + 1] == '%')
            name += cli.output[i++];
        else
            i = cli.output.find('d', i);  // %d or %0Nd, the one field FrameNames allows
    }
    return name + ".farm";
}

int Count(const std::string& text, const std::string& option, int least) {
    char* end = nullptr;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || v < least || v > 100000)
        Bad("option " + option + ": '" + text + "' is not a whole number from " +
            std::to_string(least));
    return static_cast<int>(v);
}

std::string Quoted(const std::string& word) {
    std::string q = "'";
    for (char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::string CommandLine(const std::vector<std::string>& argv) {
    std::string line;
    for (const std::string& word : argv) line += (line.empty() ? "" : " ") + Quoted(word);
    return line;
}

std::string ReadWhole(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteWhole(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw OutputError::CannotWrite(path, std::strerror(errno));
}

std::string LastLine(const std::string& text) {
    std::string t = text;
    while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
    const size_t at = t.rfind('\n');
    return at == std::string::npos ? t : t.substr(at + 1);
}

// A task as one shell line: its marker goes first, so that a part rendered again under other
// settings never keeps the marker of the old ones, and comes back, holding the task's stamp,
// once the task succeeded. `redirect` sends its standard error to its log ("" where the engine
// keeps it).
std::string TaskShellLine(const FarmTask& task, const std::string& threads,
                          const std::string& redirect) {
    return "rm -f " + Quoted(task.marker) + " && " + CommandLine(task.argv) + threads + redirect +
           " && printf '%s' " + Quoted(task.stamp) + " > " + Quoted(task.marker);
}

std::string TaskLog(const FarmPlan& plan, size_t i) {
    return plan.workDir + "/task-" + std::to_string(i) + ".log";
}

// The tasks whose products are not there (yet) from this render.
std::vector<size_t> PendingTasks(const FarmPlan& plan) {
    std::vector<size_t> pending;
    for (size_t i = 0; i < plan.tasks.size(); ++i)
        if (!TaskDone(plan.tasks[i])) pending.push_back(i);
    return pending;
}

// Names the tasks whose products are missing after a run, with the last line of their logs.
std::string FailedTasks(const FarmPlan& plan) {
    std::string failed;
    for (size_t i : PendingTasks(plan))
        failed += "\n  " + plan.tasks[i].name + " failed: " + LastLine(ReadWhole(TaskLog(plan, i)));
    return failed;
}

// The pending tasks as shell lines, each one's standard error to its log: what GNU parallel
// runs (the own pool runs the same commands itself), and what --dry-run prints.
std::string LocalShellLines(const FarmPlan& plan, const std::vector<size_t>& pending,
                            const std::string& threads) {
    std::string lines;
    for (size_t i : pending)
        lines += TaskShellLine(plan.tasks[i], threads, " 2> " + Quoted(TaskLog(plan, i))) + "\n";
    return lines;
}

// Runs the pending tasks in a pool of threads, each starting one process at a time.
void RunInPool(const FarmPlan& plan, const std::vector<size_t>& pending, int jobs,
               const std::vector<std::string>& threads) {
    std::atomic<size_t> next{0};
    std::vector<std::thread> pool;
    for (int j = 0; j < std::min<int>(jobs, static_cast<int>(pending.size())); ++j)
        pool.emplace_back([&] {
            for (size_t k; (k = next.fetch_add(1)) < pending.size();) {
                const FarmTask& task = plan.tasks[pending[k]];
                std::vector<std::string> argv = task.argv;
                argv.insert(argv.end(), threads.begin(), threads.end());
                std::error_code ec;
                fs::remove(task.marker, ec);  // as TaskShellLine's rm -f
                const ProcessResult r = RunProgram(argv, nullptr);
                // A marker or log that cannot be written leaves the task pending, and so
                // reported as failed once the pool is done.
                try {
                    if (r.Succeeded()) WriteWhole(task.marker, task.stamp);
                    WriteWhole(TaskLog(plan, pending[k]),
                               (r.started ? r.err : r.startError) +
                                   (r.Succeeded() ? "" : "\n(" + r.HowItEnded() + ")"));
                } catch (const OutputError&) {
                }
            }
        });
    for (std::thread& t : pool) t.join();
}

// `jobs` tasks at once, each with threadsPerTask threads (-1: as the render options say).
int RunLocal(const FarmCommand& command, const FarmPlan& plan, int jobs, int threadsPerTask,
             std::ostream& out, std::ostream& err) {
    const bool gnuParallel =
        command.runner == "parallel" || (command.runner.empty() && ProgramExists("parallel"));
    if (gnuParallel && !ProgramExists("parallel"))
        Bad("--runner parallel: GNU parallel is not installed (not on PATH)");
    const std::vector<size_t> pending = PendingTasks(plan);
    const std::vector<std::string> threads =
        threadsPerTask > 0 ? std::vector<std::string>{"--threads", std::to_string(threadsPerTask)}
                           : std::vector<std::string>{};
    const std::string lines =
        LocalShellLines(plan, pending, threads.empty() ? "" : " " + CommandLine(threads));
    out << (command.dryRun ? "# " : "") << "sfftrace farm: " << pending.size() << " of "
        << plan.tasks.size() << " task(s) " << (command.dryRun ? "would run" : "to run")
        << " on this machine (" << (gnuParallel ? "GNU parallel" : "own pool") << ", " << jobs
        << " at once)\n"
        << std::flush;
    if (command.dryRun) {
        out << lines;
        if (!plan.finish.empty()) out << "# then the merge\n" << CommandLine(plan.finish) << "\n";
        return 0;
    }
    if (gnuParallel)
        RunProgram({"parallel", "--will-cite", "--halt", "never", "-j", std::to_string(jobs)},
                   &lines);
    else
        RunInPool(plan, pending, jobs, threads);
    const std::string failed = FailedTasks(plan);
    if (!failed.empty()) {
        err << "sfftrace farm: not merged:" << failed << "\n";
        return 1;
    }
    if (plan.finish.empty()) return 0;
    const ProcessResult merged = RunProgram(plan.finish, nullptr);
    if (!merged.Succeeded()) {
        err << "sfftrace farm: the merge failed (" << merged.HowItEnded() << "): " << merged.err;
        return 1;
    }
    return 0;
}

// sbatch reads a % in --output as one of its patterns (%a, %j ...): a folder's own % is %%.
std::string SbatchPattern(const std::string& path) {
    std::string pattern;
    for (char c : path) pattern += c == '%' ? std::string("%%") : std::string(1, c);
    return pattern;
}

std::string JobId(const std::string& parsable) {
    std::string id = parsable.substr(0, parsable.find_first_of(";\n"));
    while (!id.empty() && (id.back() == ' ' || id.back() == '\r')) id.pop_back();
    return id;
}

// threadsPerTask -1: the render options give them; else each task takes its job's CPUs.
int RunSlurm(const FarmCommand& command, const FarmPlan& plan, int threadsPerTask,
             std::ostream& out, std::ostream& err) {
    const std::string cwd = fs::current_path().string();
    const std::vector<size_t> pending = PendingTasks(plan);
    std::string array;
    for (size_t i : pending) array += (array.empty() ? "" : ",") + std::to_string(i);

    std::string tasks = "#!/bin/sh\n# sfftrace farm: the render's tasks, one per array index.\n";
    tasks += "#SBATCH --job-name=sfftrace\n#SBATCH --output=" + SbatchPattern(plan.workDir) +
             "/task-%a.log\n";
    tasks += "cd " + Quoted(cwd) + " || exit 2\n";
    // Unless the render options say, a task takes as many threads as its job has CPUs.
    const std::string threads =
        threadsPerTask < 0 ? "" : " --threads \"${SLURM_CPUS_PER_TASK:-1}\"";
    tasks += "case \"$SLURM_ARRAY_TASK_ID\" in\n";
    for (size_t i = 0; i < plan.tasks.size(); ++i) {
        const FarmTask& t = plan.tasks[i];
        tasks += std::to_string(i) + ") # " + t.name + "\n  " + TaskShellLine(t, threads, "") +
                 "\n  ;;\n";
    }
    tasks += "*) echo \"sfftrace farm: no task $SLURM_ARRAY_TASK_ID\" >&2; exit 2 ;;\nesac\n";
    const std::string merge =
        "#!/bin/sh\n# sfftrace farm: the merge, after every task.\n"
        "#SBATCH --job-name=sfftrace-merge\n#SBATCH --output=" +
        SbatchPattern(plan.workDir) + "/merge.log\ncd " + Quoted(cwd) + " || exit 2\nexec " +
        CommandLine(plan.finish) + "\n";
    const std::string tasksScript = plan.workDir + "/tasks.sh";
    const std::string mergeScript = plan.workDir + "/merge.sh";

    std::vector<std::string> submitTasks = {"sbatch", "--parsable", "--array=" + array};
    submitTasks.insert(submitTasks.end(), command.sbatch.begin(), command.sbatch.end());
    const bool waitOnTasks = command.wait && plan.finish.empty();
    if (waitOnTasks) submitTasks.push_back("--wait");
    submitTasks.push_back(tasksScript);
    std::vector<std::string> submitMerge = {"sbatch", "--parsable"};
    submitMerge.insert(submitMerge.end(), command.sbatch.begin(), command.sbatch.end());
    if (command.wait) submitMerge.push_back("--wait");
    const auto afterTasks = [&](const std::string& arrayId) {
        std::vector<std::string> argv = submitMerge;
        if (!pending.empty())
            argv.insert(argv.end(),
                        {"--dependency=afterok:" + arrayId, "--kill-on-invalid-dep=yes"});
        argv.push_back(mergeScript);
        return argv;
    };

    if (command.dryRun) {
        out << "# " << tasksScript << "\n" << tasks << "\n";
        if (!plan.finish.empty()) out << "# " << mergeScript << "\n" << merge << "\n";
        if (!pending.empty()) out << CommandLine(submitTasks) << "\n";
        if (!plan.finish.empty()) out << CommandLine(afterTasks("ARRAY_ID")) << "\n";
        return 0;
    }
    if (!ProgramExists("sbatch"))
        Bad("--engine slurm: sbatch is not on PATH (Slurm's client commands are needed)");
    WriteWhole(tasksScript, tasks);
    WriteWhole(mergeScript, merge);
    std::string arrayId;
    if (!pending.empty()) {
        const ProcessResult r = RunProgram(submitTasks, nullptr);
        arrayId = JobId(r.out);
        if (!r.started || arrayId.empty()) {
            err << "sfftrace farm: sbatch failed (" << r.HowItEnded() << "): " << r.err
                << r.startError;
            return 1;
        }
        if (waitOnTasks && !r.Succeeded()) {
            err << "sfftrace farm: job array " << arrayId << " failed:" << FailedTasks(plan)
                << "\n";
            return 1;
        }
        out << "sfftrace farm: job array " << arrayId << ", " << pending.size() << " of "
            << plan.tasks.size() << " task(s)\n";
    } else {
        out << "sfftrace farm: every task is done already\n";
    }
    if (plan.finish.empty()) return 0;
    out << std::flush;
    const ProcessResult r = RunProgram(afterTasks(arrayId), nullptr);
    const std::string mergeId = JobId(r.out);
    if (!r.started || mergeId.empty()) {
        err << "sfftrace farm: sbatch failed (" << r.HowItEnded() << "): " << r.err << r.startError;
        return 1;
    }
    out << "sfftrace farm: merge job " << mergeId << "\n";
    if (!command.wait) return 0;
    // A merge cancelled because a task failed (--kill-on-invalid-dep) leaves sbatch --wait
    // with status 0: the tasks' products say what happened.
    const std::string failed = FailedTasks(plan);
    if (!failed.empty() || !r.Succeeded()) {
        err << "sfftrace farm: not merged:"
            << (failed.empty()
                    ? "\n  the merge failed: " + LastLine(ReadWhole(plan.workDir + "/merge.log"))
                    : failed)
            << "\n";
        return 1;
    }
    return 0;
}

}  // namespace

FarmCommand ParseFarmCommandLine(const std::vector<std::string>& args) {
    FarmCommand f;
    size_t i = 0;
    auto value = [&](const std::string& option) -> std::string {
        if (i + 1 >= args.size()) Bad("option " + option + " needs a value");
        return args[++i];
    };
    for (; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a == "--engine") {
            f.engine = value(a);
            if (f.engine != "slurm" && f.engine != "local")
                Bad("option --engine: '" + f.engine + "' is not one of local, slurm");
        } else if (a == "--tiles") {
            f.tiles = Count(value(a), a, 1);
        } else if (a == "--frames-per-task") {
            f.framesPerTask = Count(value(a), a, 1);
        } else if (a == "--jobs") {
            f.jobs = Count(value(a), a, 1);
        } else if (a == "--runner") {
            f.runner = value(a);
            if (f.runner != "parallel" && f.runner != "pool")
                Bad("option --runner: '" + f.runner + "' is not one of parallel, pool");
        } else if (a == "--wait") {
            f.wait = true;
        } else if (a == "--dry-run") {
            f.dryRun = true;
        } else if (a == "--sbatch") {
            f.sbatch.push_back(value(a));
        } else if (a == "--work-dir") {
            f.workDir = value(a);
        } else if (a == "-h" || a == "--help") {
            f.showHelp = true;
        } else {
            break;
        }
    }
    f.renderArgs.assign(args.begin() + static_cast<long>(i), args.end());
    if (!f.showHelp && f.renderArgs.empty())
        Bad("no render to farm: give SCENE -o IMAGE and its options after the farm options");
    return f;
}

std::string FarmUsageText() {
    return R"(usage: sfftrace farm [farm options] SCENE -o IMAGE [render options]

Runs one render as many tasks: the tiles of a picture (--tile, merged by sfftrace merge into the
very picture of one whole render), or, with movie options, batches of its frames (--frames).
A task whose files are all there, made under this very render (the scene, the options, the
movie files and the image names unchanged: its marker in the work folder says so), is not run
again: after a failure, the same command renders only what is missing, and after a change what
it changes.

  --engine slurm|local   slurm: a job array (one task per tile or batch) and a merge job that
                         waits for it (afterok), submitted with sbatch to the cluster of the
                         environment (SLURM_CONF); local: the tasks as processes here
                         (default local)
  --tiles N              tiles of a picture (default 8; at most one per 16 rows)
  --frames-per-task K    frames per task of a movie (default 1)
  --jobs J               local: tasks at once (default: one per core, each one thread)
  --runner parallel|pool local: run the tasks through GNU parallel (the default where it is
                         installed) or sfftrace's own pool of processes
  --wait                 slurm: wait for the merge and exit with its status (the failing
                         tasks named)
  --dry-run              print what would run (slurm: the job scripts and the sbatch
                         commands; local: the tasks' command lines and the merge); run,
                         submit and create nothing
  --sbatch OPTION        pass OPTION to sbatch (repeatable: --sbatch --partition=render)
  --work-dir DIR         where the tasks' tiles, frames, markers, scripts and logs go
                         (default: IMAGE.farm beside the image, a numbered image name without
                         its %d); on a cluster, a folder every node sees

The tasks name the scene and every file of the render options by its absolute path, and run in
the folder farm was run from (a data file not beside the scene is looked up there); the scene is
read (with its data files) before anything is submitted.
)";
}

FarmPlan PlanFarm(const FarmCommand& command, const CliOptions& cli, int frameCount,
                  const std::string& sfftrace) {
    if (cli.output.empty() || cli.output == "-")
        Bad("the render needs an image file (-o IMAGE) for the merged result");
    if (cli.scene == "-") Bad("the scene must be a file every task can read, not standard input");
    if (cli.tile.Active() || !cli.partFile.empty())
        Bad("--tile, --crop and --part-file are the farm's own; give the whole render");
    FarmPlan plan;
    plan.workDir = fs::absolute(command.workDir.empty() ? DefaultWorkDir(cli) : command.workDir)
                       .lexically_normal()
                       .string();
    // What every part is made of besides its own command line: the scene's bytes and the
    // options that decide pixels (the fingerprint tiles carry), and each movie file's bytes.
    std::string inputs =
        Fingerprint(ReadTextFile(cli.scene, FileLoc{}, "scene"), PixelSettings(cli));
    for (const std::string* file :
         {&cli.movie.eye, &cli.movie.look, &cli.movie.up, &cli.movie.angles}) {
        if (*file == "-")
            Bad("the movie files must be files every task can read, not standard input");
        if (!file->empty())
            inputs += " " + Fingerprint(ReadTextFile(*file, FileLoc{}, "movie file"), "");
    }
    const std::vector<std::string> renderArgs = WithAbsoluteFiles(command.renderArgs, cli);
    // `part` names the task's marker in the work folder.
    const auto task = [&](std::string name, const std::vector<std::string>& extra,
                          std::vector<std::string> products, const std::string& part) {
        std::vector<std::string> argv = {sfftrace};
        argv.insert(argv.end(), renderArgs.begin(), renderArgs.end());
        argv.push_back("-q");
        argv.insert(argv.end(), extra.begin(), extra.end());
        const std::string stamp = Fingerprint(inputs, CommandLine(argv));
        plan.tasks.push_back({std::move(name), std::move(argv), std::move(products),
                              plan.workDir + "/" + part + ".done", stamp});
    };
    const std::string output = fs::absolute(cli.output).string();
    if (frameCount == 0) {
        const int n = command.tiles > 0 ? command.tiles : 8;
        TileRequest last;
        last.kind = TileRequest::Kind::Tile;
        last.index = n - 1;
        last.count = n;
        WindowOf(last, cli.render.width, cli.render.height);  // more tiles than bands: refused
        plan.finish = {sfftrace, "merge", "-q", "-o", output};
        if (!cli.maskOutput.empty())
            plan.finish.insert(plan.finish.end(),
                               {"--mask", fs::absolute(cli.maskOutput).string()});
        if (!cli.rawOutput.empty())
            plan.finish.insert(plan.finish.end(), {"--raw", fs::absolute(cli.rawOutput).string()});
        for (int i = 0; i < n; ++i) {
            const std::string tile = std::to_string(i) + "/" + std::to_string(n);
            const std::string part = "tile-" + std::to_string(i) + "-of-" + std::to_string(n);
            const std::string file = plan.workDir + "/" + part + ".exr";
            task("tile " + tile, {"--tile", tile, "--part-file", file}, {file}, part);
            plan.finish.push_back(file);
        }
        return plan;
    }
    const int k = command.framesPerTask;
    const std::string ext = fs::path(cli.output).extension().string();
    if (!cli.numberedFrames) {
        if (!cli.maskOutput.empty() || !cli.rawOutput.empty())
            Bad("a movie in one file is farmed without --mask and --raw; give them numbered "
                "names (%d) instead");
        plan.finish = {sfftrace, "merge", "-q", "-o", output};
    }
    for (int first = 1; first <= frameCount; first += k) {
        const int last = std::min(frameCount, first + k - 1);
        const std::string range = std::to_string(first) + "-" + std::to_string(last);
        const std::string part = "frames-" + range;
        if (cli.numberedFrames) {
            std::vector<std::string> files;
            for (int frame = first; frame <= last; ++frame)
                for (const auto& [given, names] : {std::pair{&cli.output, &cli.outputFrames},
                                                   std::pair{&cli.maskOutput, &cli.maskFrames},
                                                   std::pair{&cli.rawOutput, &cli.rawFrames}})
                    if (!given->empty()) files.push_back(fs::absolute(names->Name(frame)).string());
            task("frames " + range, {"--frames", range}, std::move(files), part);
        } else {
            const std::string file = plan.workDir + "/" + part + ext;
            task("frames " + range, {"--frames", range, "--part-file", file}, {file}, part);
            plan.finish.push_back(file);
        }
    }
    return plan;
}

bool TaskDone(const FarmTask& task) {
    const auto made = [](const std::string& file) {
        std::error_code ec;
        return fs::is_regular_file(file, ec);
    };
    return ReadWhole(task.marker) == task.stamp &&
           std::all_of(task.products.begin(), task.products.end(), made);
}

int RunFarm(const FarmCommand& command, const FarmPlan& plan, std::ostream& out,
            std::ostream& err) {
    if (!command.dryRun) {
        std::error_code ec;
        fs::create_directories(plan.workDir, ec);
        if (ec) throw OutputError::CannotWrite(plan.workDir, ec.message());
    }
    // Local tasks share the cores; a Slurm task takes the CPUs its job asks for.
    const bool threadsGiven = std::find(command.renderArgs.begin(), command.renderArgs.end(),
                                        "--threads") != command.renderArgs.end();
    if (command.engine == "slurm") return RunSlurm(command, plan, threadsGiven ? -1 : 0, out, err);
    // -1: the render options give the threads.
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    const int jobs = command.jobs > 0 ? command.jobs : static_cast<int>(cores);
    return RunLocal(command, plan, jobs,
                    threadsGiven ? -1 : std::max(1, static_cast<int>(cores) / jobs), out, err);
}

}  // namespace sfft
