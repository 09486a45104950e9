// Uses the installed public API only: reads a renderer's EXR, computes, writes the result,
// and finds the OCIO config installed beside the library.
//   consumer PREFIX IN.exr OUT.exr
#include <ssdo/ssdo.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace {
int fail(const std::string& what)
{
    std::fprintf(stderr, "consumer: %s\n", what.c_str());
    return 1;
}
}  // namespace

int main(int argc, char** argv)
{
    if (argc != 4)
        return fail("usage: consumer PREFIX IN.exr OUT.exr");
    namespace fs = std::filesystem;
    const fs::path prefix = fs::canonical(argv[1]);
    ssdo::Settings s;
    if (!s.validate())
        return fail("the default settings do not validate");
    s.radius = -1;
    if (s.validate())
        return fail("a negative radius must be refused");
    s = ssdo::Settings{};

    // The bundled config: the installed copy (PREFIX/share/ssdo/ocio), found from the
    // installed library's own location, not the source tree's.
    const std::string bundled = ssdo::ColorPipeline::bundled_config_path();
    if (bundled.empty() || fs::canonical(bundled).string().rfind(prefix.string() + "/", 0) != 0)
        return fail("the bundled OCIO config found is '" + bundled + "', not the one installed under " +
                    prefix.string());
    ssdo::ColorPipeline color;
    if (ssdo::Status st = ssdo::ColorPipeline::create(color); !st)
        return fail(st.message());
    if (color.config_source() != "bundled")
        return fail("config source '" + color.config_source() + "' (is $OCIO set?)");

    ssdo::Frame frame;
    if (ssdo::Status st = ssdo::read_frame(frame, argv[2]); !st)
        return fail(st.message());
    ssdo::Result r;
    if (ssdo::Status st = ssdo::compute(r, frame, ssdo::Environment::constant(1, 1, 1), s); !st)
        return fail(st.message());
    if (r.ao.size() != frame.pixels() || r.direct.size() != 3 * frame.pixels())
        return fail("the result's layers have the wrong size");
    size_t occluded = 0;
    for (float a : r.ao) {
        if (!(a >= 0 && a <= 1))
            return fail("SSAO outside [0, 1]");
        occluded += a < 0.9f;
    }
    if (occluded == 0)
        return fail("no occlusion at all on the input");
    if (ssdo::Status st = ssdo::write_result(argv[3], r, argv[2]); !st)
        return fail(st.message());
    // Read back: the written file is a frame again (its input channels were copied), and
    // its result part is there.
    ssdo::Frame again;
    if (ssdo::Status st = ssdo::read_frame(again, argv[3]); !st)
        return fail("the written file does not read back: " + st.message());
    if (again.width != frame.width || again.height != frame.height)
        return fail("the written file has another size");
    std::printf("ssdo %s consumer ok: %zu of %zu pixels occluded, config %s\n", SSDO_VERSION_STRING, occluded,
                r.ao.size(), bundled.c_str());
    return 0;
}
