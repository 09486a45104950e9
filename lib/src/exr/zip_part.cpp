// SPDX-License-Identifier: Apache-2.0
// The result part's ZIP chunks, compressed with libdeflate (exr/zip_part.h).

#include "exr/zip_part.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfIO.h>
#include <libdeflate.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace ssdo::exr {

namespace {

bool little_endian()
{
    const std::uint16_t one = 1;
    unsigned char b;
    std::memcpy(&b, &one, 1);
    return b == 1;
}

// An OpenEXR output stream into a string.
class StringOStream : public Imf::OStream {
public:
    StringOStream() : Imf::OStream("memory") {}
    void write(const char c[], int n) override
    {
        if (pos_ + size_t(n) > s_.size())
            s_.resize(pos_ + size_t(n));
        std::memcpy(&s_[pos_], c, size_t(n));
        pos_ += size_t(n);
    }
    std::uint64_t tellp() override { return pos_; }
    void seekp(std::uint64_t pos) override { pos_ = size_t(pos); }
    std::string& str() { return s_; }

private:
    std::string s_;
    size_t pos_ = 0;
};

void put32(std::string& s, std::uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        s.push_back(char((v >> (8 * i)) & 0xff));
}

void put64(std::string& s, std::uint64_t v)
{
    for (int i = 0; i < 8; ++i)
        s.push_back(char((v >> (8 * i)) & 0xff));
}

// OpenEXR's ZIP predictor: each byte as its difference from the one before, plus 128.
void predict(const unsigned char* __restrict in, unsigned char* __restrict out, size_t n)
{
    out[0] = in[0];
    for (size_t i = 1; i < n; ++i)
        out[i] = static_cast<unsigned char>(in[i] - in[i - 1] + 128);
}

}  // namespace

bool MemoryIStream::read(char c[], int n)
{
    if (n < 0 || pos_ + size_t(n) > s_.size())
        throw std::runtime_error("unexpected end of the compressed result part");
    std::memcpy(c, s_.data() + pos_, size_t(n));
    pos_ += size_t(n);
    return pos_ < s_.size();
}

bool zip_part_supported(const Imf::Header& header)
{
    return little_endian() && !header.hasTileDescription() && header.lineOrder() == Imf::INCREASING_Y &&
           (header.compression() == Imf::ZIP_COMPRESSION || header.compression() == Imf::ZIPS_COMPRESSION);
}

std::string zip_part_file(const Imf::Header& header, const std::vector<ChannelSource>& channels, int nthreads)
{
    const Imath::Box2i dw = header.dataWindow();
    const size_t W = size_t(dw.max.x - dw.min.x + 1);
    const int H = dw.max.y - dw.min.y + 1;
    const int lines = header.compression() == Imf::ZIPS_COMPRESSION ? 1 : 16;  // scanlines a chunk
    const int nchunks = (H + lines - 1) / lines;
    struct Channel {
        const ChannelSource* src;
        bool half;
    };
    std::vector<Channel> order;  // the header's order (by name): how a chunk's lines hold them
    size_t line_bytes = 0;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
        const auto src = std::find_if(channels.begin(), channels.end(),
                                      [&](const ChannelSource& c) { return c.name == it.name(); });
        if (src == channels.end() || it.channel().xSampling != 1 || it.channel().ySampling != 1 ||
            it.channel().type == Imf::UINT)
            throw std::invalid_argument(std::string("zip_part_file: no float source for channel ") + it.name());
        order.push_back({&*src, it.channel().type == Imf::HALF});
        line_bytes += W * (order.back().half ? 2 : 4);
    }
    const int level = std::clamp(header.zipCompressionLevel(), 1, 9);

    // Chunk k: its lines' channels packed (little-endian, as OpenEXR stores them), the
    // bytes split into the even ones then the odd ones, through the predictor, then
    // deflated as a zlib stream. A chunk that would not shrink is stored as packed, as
    // OpenEXR does.
    std::vector<std::string> chunks(static_cast<size_t>(nchunks));
    std::atomic<int> next{0};
    auto work = [&] {
        libdeflate_compressor* z = libdeflate_alloc_compressor(level);
        if (!z)
            return;  // its chunks are left to the others (the one on this thread always runs)
        std::vector<unsigned char> split, pred, packed;
        for (int k; (k = next.fetch_add(1)) < nchunks;) {
            const int y0 = k * lines, y1 = std::min(H, y0 + lines);
            // Packed straight into the split halves: every value starts at an even byte,
            // so a float's bytes 0 and 2 are even ones and 1 and 3 odd; a half's 0 and 1.
            const size_t n = line_bytes * size_t(y1 - y0);
            split.resize(n);
            pred.resize(n);
            unsigned char* even = split.data();
            unsigned char* odd = split.data() + n / 2;
            for (int y = y0; y < y1; ++y)
                for (const Channel& c : order) {
                    const float* src = c.src->data + size_t(y) * W * c.src->stride;
                    const size_t stride = c.src->stride;
                    if (c.half) {
                        for (size_t x = 0; x < W; ++x) {
                            const std::uint16_t bits = Imath::half(src[x * stride]).bits();
                            *even++ = static_cast<unsigned char>(bits & 0xff);
                            *odd++ = static_cast<unsigned char>(bits >> 8);
                        }
                    } else {
                        for (size_t x = 0; x < W; ++x) {
                            std::uint32_t bits;
                            std::memcpy(&bits, &src[x * stride], 4);
                            even[0] = static_cast<unsigned char>(bits & 0xff);
                            even[1] = static_cast<unsigned char>((bits >> 16) & 0xff);
                            odd[0] = static_cast<unsigned char>((bits >> 8) & 0xff);
                            odd[1] = static_cast<unsigned char>(bits >> 24);
                            even += 2, odd += 2;
                        }
                    }
                }
            predict(split.data(), pred.data(), n);
            packed.resize(libdeflate_zlib_compress_bound(z, n));
            size_t m = libdeflate_zlib_compress(z, pred.data(), n, packed.data(), packed.size());
            const unsigned char* body = packed.data();
            if (m == 0 || m >= n) {  // stored as packed: the halves interleaved again
                for (size_t i = 0; i < n / 2; ++i)
                    packed[2 * i] = split[i], packed[2 * i + 1] = split[n / 2 + i];
                m = n;
            }
            std::string& out = chunks[size_t(k)];
            out.reserve(8 + m);
            put32(out, std::uint32_t(dw.min.y + y0));
            put32(out, std::uint32_t(m));
            out.append(reinterpret_cast<const char*>(body), m);
        }
        libdeflate_free_compressor(z);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < std::max(1, nthreads); ++t)
        pool.emplace_back(work);
    work();
    for (std::thread& t : pool)
        t.join();
    for (const std::string& c : chunks)
        if (c.empty())
            throw std::bad_alloc();  // no compressor could be allocated on any thread

    // The file: magic, version (2; the long-names flag when a name needs it), the header,
    // the offset table, the chunks.
    Imf::Header h = header;
    h.erase("name");  // a single-part file; the multi-part output's part has its own
    h.erase("type");
    bool long_names = false;
    for (auto it = h.begin(); it != h.end(); ++it)
        long_names = long_names || std::strlen(it.name()) > 31 || std::strlen(it.attribute().typeName()) > 31;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it)
        long_names = long_names || std::strlen(it.name()) > 31;
    StringOStream os;
    std::string start;
    put32(start, 20000630u);  // 76 2f 31 01
    put32(start, 2u | (long_names ? 0x400u : 0u));
    os.write(start.data(), int(start.size()));
    h.writeTo(os);
    std::string& file = os.str();
    std::uint64_t offset = file.size() + 8 * size_t(nchunks);
    for (const std::string& c : chunks) {
        put64(file, offset);
        offset += c.size();
    }
    file.reserve(size_t(offset));
    for (std::string& c : chunks) {
        file += c;
        std::string().swap(c);
    }
    return std::move(file);
}

}  // namespace ssdo::exr
