// SPDX-License-Identifier: Apache-2.0
// Colour conversion of whole frames and results: which buffers are colour and which
// are data is decided here, once.
#include <ssdo/color.h>
#include <ssdo/frame.h>

namespace ssdo {

namespace {
Status convert_all(std::initializer_list<std::pair<std::vector<float>*, const char*>> bufs,
                   const ColorPipeline& pipeline, const std::string& from, const std::string& to, int nthreads)
{
    for (auto [buf, name] : bufs) {
        if (buf->empty())
            continue;
        if (Status st = pipeline.convert(*buf, from, to, nthreads); !st)
            return st.with_context(name);
    }
    return Status::OK();
}
}  // namespace

Status convert_frame_colors(Frame& frame, const ColorPipeline& pipeline, const std::string& aov_space,
                            const std::string& working_space, int nthreads)
{
    return convert_all({{&frame.albedo, "albedo AOV"}, {&frame.direct, "direct AOV"}}, pipeline, aov_space,
                       working_space, nthreads);
}

Status convert_result_colors(Result& result, const ColorPipeline& pipeline, const std::string& working_space,
                             const std::string& output_space, int nthreads)
{
    return convert_all({{&result.direct, "SSDO_direct"}, {&result.indirect, "SSDO_indirect"},
                        {&result.beauty, "SSDO_beauty"}},
                       pipeline, working_space, output_space, nthreads);
}

}  // namespace ssdo
