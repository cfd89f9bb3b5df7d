#include "splatcast/train/video.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/display.h>
#include <libavutil/imgutils.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cmath>
#include <cstring>
#include <span>
#include <vector>

#include "splatcast/core/file_io.h"

namespace splatcast::train {

using core::make_error;

namespace {
std::string av_error(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

// JPEG's full-range ("J") YUV formats are deprecated in libswscale (it warns on every context): the
// plain format with the full range set on the context instead.
AVPixelFormat plain_format(AVPixelFormat f, bool& full_range) {
  full_range = true;
  switch (f) {
    case AV_PIX_FMT_YUVJ420P: return AV_PIX_FMT_YUV420P;
    case AV_PIX_FMT_YUVJ422P: return AV_PIX_FMT_YUV422P;
    case AV_PIX_FMT_YUVJ444P: return AV_PIX_FMT_YUV444P;
    case AV_PIX_FMT_YUVJ440P: return AV_PIX_FMT_YUV440P;
    case AV_PIX_FMT_YUVJ411P: return AV_PIX_FMT_YUV411P;
    default: full_range = false; return f;
  }
}

// A YUV ↔ RGB context for `from` → `to` with the full range where a J format asked for it.
SwsContext* rgb_context(SwsContext* cached, int w, int h, AVPixelFormat from, AVPixelFormat to) {
  bool from_full = false, to_full = false;
  from = plain_format(from, from_full);
  to = plain_format(to, to_full);
  SwsContext* c = sws_getCachedContext(cached, w, h, from, w, h, to, SWS_BILINEAR, nullptr, nullptr, nullptr);
  if (c && (from_full || to_full)) {
    int* inv = nullptr;
    int* table = nullptr;
    int src_range = 0, dst_range = 0, brightness = 0, contrast = 0, saturation = 0;
    if (sws_getColorspaceDetails(c, &inv, &src_range, &table, &dst_range, &brightness, &contrast, &saturation) >= 0) {
      sws_setColorspaceDetails(c, inv, from_full ? 1 : src_range, table, to_full ? 1 : dst_range, brightness, contrast, saturation);
    }
  }
  return c;
}
}  // namespace

struct VideoReader::State {
  std::string path;
  VideoLimits limits;
  VideoInfo info;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVPacket* packet = nullptr;
  AVFrame* frame = nullptr;
  SwsContext* sws = nullptr;
  uint8_t* rgb[4] = {nullptr, nullptr, nullptr, nullptr};
  int rgb_stride[4] = {0, 0, 0, 0};
  int stream = -1;
  int64_t decoded = 0;
  bool flushing = false, done = false;

  ~State() {
    av_freep(&rgb[0]);
    sws_freeContext(sws);
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&codec);
    avformat_close_input(&format);
  }
};

VideoReader::VideoReader(std::unique_ptr<State> state) : state_(std::move(state)) {}
VideoReader::VideoReader(VideoReader&&) noexcept = default;
VideoReader& VideoReader::operator=(VideoReader&&) noexcept = default;
VideoReader::~VideoReader() = default;

const VideoInfo& VideoReader::info() const { return state_->info; }
int64_t VideoReader::decoded() const { return state_->decoded; }

core::Result<VideoReader> VideoReader::open(const std::filesystem::path& path, const VideoLimits& limits) {
  auto s = std::make_unique<State>();
  s->path = path.string();
  s->limits = limits;
  av_log_set_level(AV_LOG_ERROR);
  if (int rc = avformat_open_input(&s->format, s->path.c_str(), nullptr, nullptr); rc < 0) {
    return make_error("{}: not a video libav can open ({})", s->path, av_error(rc));
  }
  if (int rc = avformat_find_stream_info(s->format, nullptr); rc < 0) return make_error("{}: no stream information ({})", s->path, av_error(rc));
  const AVCodec* decoder = nullptr;
  s->stream = av_find_best_stream(s->format, AVMEDIA_TYPE_VIDEO, -1, -1, &decoder, 0);
  if (s->stream < 0 || !decoder) return make_error("{}: no video stream libav can decode", s->path);
  AVStream* st = s->format->streams[s->stream];
  s->codec = avcodec_alloc_context3(decoder);
  if (!s->codec) return make_error("{}: out of memory", s->path);
  if (int rc = avcodec_parameters_to_context(s->codec, st->codecpar); rc < 0) return make_error("{}: {}", s->path, av_error(rc));
  s->codec->thread_count = 0;  // libav picks
  if (int rc = avcodec_open2(s->codec, decoder, nullptr); rc < 0) return make_error("{}: the {} decoder failed to open ({})", s->path, decoder->name, av_error(rc));
  VideoInfo& i = s->info;
  i.codec = decoder->name;
  i.width = s->codec->width;
  i.height = s->codec->height;
  if (i.width < 1 || i.height < 1 || i.width > limits.max_side || i.height > limits.max_side) {
    return make_error("{}: a {}x{} video (1..{} pixels a side)", s->path, i.width, i.height, limits.max_side);
  }
  const AVRational rate = st->avg_frame_rate.num > 0 && st->avg_frame_rate.den > 0 ? st->avg_frame_rate : st->r_frame_rate;
  i.fps = rate.den > 0 ? av_q2d(rate) : 0;
  i.frames = st->nb_frames;
  if (st->duration != AV_NOPTS_VALUE) i.duration_s = static_cast<double>(st->duration) * av_q2d(st->time_base);
  else if (s->format->duration != AV_NOPTS_VALUE) i.duration_s = static_cast<double>(s->format->duration) / AV_TIME_BASE;
  if (i.frames > limits.max_frames) return make_error("{}: {} frames, more than {}", s->path, i.frames, limits.max_frames);
  size_t matrix_size = 0;
  const uint8_t* matrix = av_stream_get_side_data(st, AV_PKT_DATA_DISPLAYMATRIX, &matrix_size);  // libav 5.1 (Debian 12)
  if (matrix && matrix_size >= 9 * sizeof(int32_t)) {
    int32_t m[9];
    std::memcpy(m, matrix, sizeof m);
    const double r = av_display_rotation_get(m);
    if (std::isfinite(r)) i.rotation_degrees = static_cast<int>(std::lround(-r));
  }
  s->packet = av_packet_alloc();
  s->frame = av_frame_alloc();
  if (!s->packet || !s->frame) return make_error("{}: out of memory", s->path);
  return VideoReader(std::move(s));
}

core::Result<bool> VideoReader::next(core::ImageRGB8& out) {
  State& s = *state_;
  while (!s.done) {
    const int rc = avcodec_receive_frame(s.codec, s.frame);
    if (rc == 0) {
      if (s.decoded >= s.limits.max_frames) return make_error("{}: more than {} frames", s.path, s.limits.max_frames);
      if (s.frame->width != s.info.width || s.frame->height != s.info.height) {
        return make_error("{}: frame {} is {}x{}, the video {}x{} (a size change mid-stream is not supported)", s.path, s.decoded, s.frame->width,
                          s.frame->height, s.info.width, s.info.height);
      }
      s.sws = rgb_context(s.sws, s.frame->width, s.frame->height, static_cast<AVPixelFormat>(s.frame->format), AV_PIX_FMT_RGB24);
      if (!s.sws) return make_error("{}: frame {}: no conversion from pixel format {} to RGB", s.path, s.decoded, s.frame->format);
      // libswscale writes whole SIMD blocks: into its own aligned, padded buffer, then row by row out.
      if (!s.rgb[0]) {
        if (av_image_alloc(s.rgb, s.rgb_stride, s.info.width, s.info.height + 1, AV_PIX_FMT_RGB24, 64) < 0) return make_error("{}: out of memory", s.path);
      }
      sws_scale(s.sws, s.frame->data, s.frame->linesize, 0, s.frame->height, s.rgb, s.rgb_stride);
      out.width = s.frame->width;
      out.height = s.frame->height;
      const size_t row = static_cast<size_t>(out.width) * 3;
      out.pixels.resize(row * static_cast<size_t>(out.height));
      for (int y = 0; y < out.height; ++y) std::memcpy(out.pixels.data() + row * static_cast<size_t>(y), s.rgb[0] + static_cast<ptrdiff_t>(y) * s.rgb_stride[0], row);
      av_frame_unref(s.frame);
      ++s.decoded;
      return true;
    }
    if (rc == AVERROR_EOF) {
      s.done = true;
      break;
    }
    if (rc != AVERROR(EAGAIN)) return make_error("{}: frame {} does not decode ({})", s.path, s.decoded, av_error(rc));
    if (s.flushing) {
      s.done = true;
      break;
    }
    // Feed the decoder the next packet of our stream (or the end).
    for (;;) {
      const int read = av_read_frame(s.format, s.packet);
      if (read == AVERROR_EOF) {
        s.flushing = true;
        avcodec_send_packet(s.codec, nullptr);
        break;
      }
      if (read < 0) return make_error("{}: reading after frame {} failed ({})", s.path, s.decoded, av_error(read));
      if (s.packet->stream_index != s.stream) {
        av_packet_unref(s.packet);
        continue;
      }
      const int sent = avcodec_send_packet(s.codec, s.packet);
      av_packet_unref(s.packet);
      if (sent < 0 && sent != AVERROR(EAGAIN)) return make_error("{}: frame {} does not decode ({})", s.path, s.decoded, av_error(sent));
      break;
    }
  }
  return false;
}

core::Result<core::ImageRGB8> read_image_file(const std::filesystem::path& path, std::string* codec) {
  auto v = VideoReader::open(path);
  if (!v) return v.error();
  core::ImageRGB8 out;
  auto r = v->next(out);
  if (!r) return make_error("{}: {}", path.string(), r.message());
  if (!*r) return make_error("{}: holds no picture", path.string());
  if (codec) *codec = v->info().codec;
  return out;
}

core::Status write_jpeg(const core::ImageRGB8& image, const std::filesystem::path& path, int quality) {
  if (image.width < 1 || image.height < 1 || image.pixels.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 3) {
    return make_error("{}: not an RGB image", path.string());
  }
  const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_MJPEG);
  if (!codec) return make_error("{}: this libavcodec has no MJPEG encoder", path.string());
  AVCodecContext* ctx = avcodec_alloc_context3(codec);
  AVFrame* frame = av_frame_alloc();
  AVPacket* packet = av_packet_alloc();
  SwsContext* sws = nullptr;
  auto cleanup = [&] {
    sws_freeContext(sws);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&ctx);
  };
  auto fail = [&](const std::string& what, int code) {
    cleanup();
    return make_error("{}: {}: {}", path.string(), what, av_error(code));
  };
  if (!ctx || !frame || !packet) {
    cleanup();
    return make_error("{}: out of memory", path.string());
  }
  ctx->width = image.width;
  ctx->height = image.height;
  ctx->pix_fmt = AV_PIX_FMT_YUVJ420P;
  ctx->time_base = AVRational{1, 25};
  ctx->flags |= AV_CODEC_FLAG_QSCALE;
  ctx->global_quality = FF_QP2LAMBDA * std::clamp(quality, 1, 31);
  if (int e = avcodec_open2(ctx, codec, nullptr); e < 0) return fail("cannot open the MJPEG encoder", e);
  frame->format = ctx->pix_fmt;
  frame->width = image.width;
  frame->height = image.height;
  frame->quality = ctx->global_quality;
  if (int e = av_frame_get_buffer(frame, 0); e < 0) return fail("cannot allocate a frame", e);
  sws = rgb_context(nullptr, image.width, image.height, AV_PIX_FMT_RGB24, AV_PIX_FMT_YUVJ420P);
  if (!sws) {
    cleanup();
    return make_error("{}: no RGB to YUV conversion", path.string());
  }
  const uint8_t* src[1] = {image.pixels.data()};
  const int src_stride[1] = {3 * image.width};
  sws_scale(sws, src, src_stride, 0, image.height, frame->data, frame->linesize);
  if (int e = avcodec_send_frame(ctx, frame); e < 0) return fail("encoding", e);
  if (int e = avcodec_receive_packet(ctx, packet); e < 0) return fail("encoding", e);
  const auto bytes = std::as_bytes(std::span(packet->data, static_cast<size_t>(packet->size)));
  const std::vector<std::byte> copy(bytes.begin(), bytes.end());
  cleanup();
  return core::write_file_atomic(path, copy, "JPEG");
}

}  // namespace splatcast::train
