#include "app/diff.h"

#include <gtest/gtest.h>

#include <cmath>

#include "util/error.h"

namespace sfft {
namespace {

Comparison Counted(unsigned long long failed, unsigned long long warned, double maxError) {
    Comparison c;
    c.pixels = 1000;
    c.failed = failed;
    c.warned = warned;
    c.maxError = maxError;
    return c;
}

// idiff 2.4's decisions, boundaries included: "more than P %", "more than H".
TEST(Judge, FailsOverThePercentAndTheHardLimitOnly) {
    CompareThresholds t;
    t.failPercent = 1;                                            // 10 of 1000 pixels may fail
    EXPECT_EQ(Judge(t, Counted(10, 10, 0.5)), Verdict::Warning);  // warnPercent 0
    EXPECT_EQ(Judge(t, Counted(11, 11, 0.5)), Verdict::Failure);
    t.hardFail = 0.5f;
    EXPECT_EQ(Judge(t, Counted(10, 10, 0.5)), Verdict::Warning);
    EXPECT_EQ(Judge(t, Counted(10, 10, 0.51)), Verdict::Failure);
    t.warnPercent = 1;
    EXPECT_EQ(Judge(t, Counted(10, 10, 0.4)), Verdict::Pass);
    t.hardWarn = 0.3f;
    EXPECT_EQ(Judge(t, Counted(10, 10, 0.4)), Verdict::Warning);
}

// As with idiff, pixels that only warn never make a warning: the verdict is looked at only
// when more pixels fail than allowFailures.
TEST(Judge, WarningsAloneAndAllowedFailuresPass) {
    CompareThresholds t;
    EXPECT_EQ(Judge(t, Counted(0, 500, 0.9)), Verdict::Pass);
    t.allowFailures = 20;
    EXPECT_EQ(Judge(t, Counted(20, 20, 1.0)), Verdict::Pass);
    EXPECT_EQ(Judge(t, Counted(21, 21, 1.0)), Verdict::Failure);
}

TEST(DiffCommandLine, TakesIdiffsSpellingsAndLongOnes) {
    const DiffCommand d = ParseDiffCommandLine(
        {"-fail", "0.02", "--failpercent=0.5", "--hardfail", "0.3", "-warn", "0.01", "ref.png",
         "--blur", "2", "--mask", "m.png", "-o", "d.png", "--scale", "4", "img.pic", "--json"});
    EXPECT_EQ(d.reference, "ref.png");
    EXPECT_EQ(d.image, "img.pic");
    EXPECT_FLOAT_EQ(d.settings.thresholds.fail, 0.02f);
    EXPECT_FLOAT_EQ(d.settings.thresholds.failPercent, 0.5f);
    EXPECT_FLOAT_EQ(d.settings.thresholds.hardFail, 0.3f);
    EXPECT_FLOAT_EQ(d.settings.thresholds.warn, 0.01f);
    EXPECT_EQ(d.settings.blurRadius, 2);
    EXPECT_EQ(d.settings.mask, "m.png");
    EXPECT_EQ(d.settings.difference, "d.png");
    EXPECT_FLOAT_EQ(d.settings.differenceScale, 4.0f);
    EXPECT_TRUE(d.json);
}

TEST(DiffCommandLine, DefaultsAreIdiffs) {
    const CompareThresholds t = ParseDiffCommandLine({"a.png", "b.png"}).settings.thresholds;
    EXPECT_FLOAT_EQ(t.fail, 1e-6f);
    EXPECT_FLOAT_EQ(t.warn, 1e-6f);
    EXPECT_EQ(t.failPercent, 0.0f);
    EXPECT_EQ(t.warnPercent, 0.0f);
    EXPECT_TRUE(std::isinf(t.hardFail));
    EXPECT_TRUE(std::isinf(t.hardWarn));
    EXPECT_EQ(t.allowFailures, 0);
}

TEST(DiffCommandLine, RefusesWhatItCannotRun) {
    const auto message = [](std::vector<std::string> args) {
        try {
            ParseDiffCommandLine(args);
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message({"--fial", "1", "a", "b"}).find("did you mean --fail?"), std::string::npos);
    // A name of one letter is near every other one-letter option: no guess, no "--o".
    EXPECT_EQ(message({"-x", "a", "b"}),
              "sfftrace diff: unknown option '-x'; sfftrace diff --help lists them");
    EXPECT_NE(message({"--scael", "2", "a", "b"}).find("did you mean --scale?"), std::string::npos);
    EXPECT_NE(message({"--fail"}).find("--fail needs a value"), std::string::npos);
    EXPECT_NE(message({"--fail", "-1", "a", "b"}).find("not a number of 0 or more"),
              std::string::npos);
    EXPECT_NE(message({"--blur", "1.5", "a", "b"}).find("whole number"), std::string::npos);
    EXPECT_NE(message({"a"}).find("needs two images"), std::string::npos);
    EXPECT_NE(message({"a", "b", "c"}).find("(3 given)"), std::string::npos);
    EXPECT_NE(message({"--json=1", "a", "b"}).find("takes no value"), std::string::npos);
}

}  // namespace
}  // namespace sfft
