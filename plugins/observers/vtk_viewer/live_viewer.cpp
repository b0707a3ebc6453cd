#include "live_viewer.hpp"

#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <unordered_map>

#include <opencv2/imgproc.hpp>
#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkImageActor.h>
#include <vtkImageData.h>
#include <vtkImageMapper3D.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkObjectFactory.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSMPTools.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

#include "semesh/viewer/display.hpp"
#include "semesh/viewer/panel_window.hpp"
#include "semesh/errors.hpp"
#include "semesh/spatial_key.hpp"
#include "semesh/viewer/vtk_scene.hpp"

namespace semesh::live {

namespace {

const std::vector<std::string>& liveModes() {
  static const std::vector<std::string> modes{"label", "instance", "s_sem", "s_geom", "category", "height"};
  return modes;
}

std::uint64_t chunkKey(const BlockIndex& b, int edge) {
  auto div = [edge](int v) { return (v >= 0 ? v : v - edge + 1) / edge; };  // rounds down
  return spatialKey(div(b.x()), div(b.y()), div(b.z()));
}

/// The camera frame with its mask's classes blended in, 320 pixels wide, as VTK image data
/// (rows bottom-up).
vtkSmartPointer<vtkImageData> insetImage(const LabelledFrame& f, const ClassTable& classes) {
  const cv::Mat& src = f.frame.image;
  if (src.empty()) return nullptr;
  const double scale = 320.0 / src.cols;
  cv::Mat rgb;
  if (src.channels() == 1) cv::cvtColor(src, rgb, cv::COLOR_GRAY2RGB);
  else cv::cvtColor(src, rgb, cv::COLOR_BGR2RGB);
  cv::resize(rgb, rgb, cv::Size(), scale, scale, cv::INTER_AREA);
  if (f.mask && !f.mask->segment_ids.empty()) {
    cv::Mat ids;
    cv::resize(f.mask->segment_ids, ids, rgb.size(), 0, 0, cv::INTER_NEAREST);
    std::unordered_map<std::uint32_t, Rgb> colour;
    for (const PanopticSegment& s : f.mask->segments) colour[s.id] = classes.colourOf(static_cast<std::uint16_t>(s.category_id));
    for (int y = 0; y < rgb.rows; ++y)
      for (int x = 0; x < rgb.cols; ++x) {
        auto it = colour.find(static_cast<std::uint32_t>(ids.at<std::int32_t>(y, x)));
        if (it == colour.end()) continue;
        cv::Vec3b& p = rgb.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>((p[k] + it->second[static_cast<std::size_t>(k)]) / 2);
      }
  }
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(rgb.cols, rgb.rows, 1);
  img->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* dst = static_cast<std::uint8_t*>(img->GetScalarPointer());
  for (int y = 0; y < rgb.rows; ++y)
    std::copy_n(rgb.ptr<std::uint8_t>(rgb.rows - 1 - y), 3 * rgb.cols, dst + static_cast<std::ptrdiff_t>(3) * rgb.cols * y);
  return img;
}

}  // namespace

/// Everything VTK, living on the render thread.
struct LiveViewer::Scene {
  struct Chunk {
    std::map<BlockIndex, std::shared_ptr<const SemanticMesh>, BlockOrder> blocks;
    vtkSmartPointer<vtkActor> actor;
    view::Colouring counts;  ///< only its counts, for the legend over every chunk
    bool dirty = true;
  };

  LiveViewer& owner;
  const ViewerSettings& s;
  view::ColourRequest request;
  vtkSmartPointer<vtkRenderWindow> window;
  vtkSmartPointer<vtkRenderWindowInteractor> interactor;
  vtkSmartPointer<vtkRenderer> renderer, legend_strip, inset;
  std::unordered_map<std::uint64_t, Chunk> chunks;
  vtkSmartPointer<vtkActor> scan_actor, path_actor;
  vtkSmartPointer<vtkPoints> path_points;
  vtkSmartPointer<vtkPolyData> path;
  vtkSmartPointer<vtkImageActor> image_actor;
  vtkSmartPointer<vtkProp> legend;
  vtkSmartPointer<vtkTextActor> status;
  float z_lo = INFINITY, z_hi = -INFINITY;
  bool follow = true, legend_dirty = true;  ///< follow: frame the growing map until the user moves the camera
  std::chrono::steady_clock::time_point next_frame{};
  std::size_t scan_number = 0;
  std::function<bool(char)> on_key;  ///< the window's keys (also pressKey())

  Scene(LiveViewer& o) : owner(o), s(o.settings_) {
    request.mode = s.colour;
    request.classes = s.classes;
    request.tau_sem = s.tau_sem;
    request.tau_geom = s.tau_geom;
    window = vtkSmartPointer<vtkRenderWindow>::New();
    window->SetSize(s.width, s.height);
    window->SetWindowName("semesh");
    // The map on the left; a strip on the right holds the legend above the camera inset,
    // so neither ever covers the map.
    const double split = 1.0 - view::kLegendStrip;
    renderer = vtkSmartPointer<vtkRenderer>::New();
    renderer->SetBackground(0.12, 0.12, 0.14);
    renderer->SetViewport(0.0, 0.0, split, 1.0);
    renderer->SetLayer(0);
    window->AddRenderer(renderer);
    legend_strip = vtkSmartPointer<vtkRenderer>::New();
    legend_strip->SetBackground(0.09, 0.09, 0.11);
    legend_strip->SetViewport(split, 0.3, 1.0, 1.0);
    legend_strip->SetLayer(0);
    legend_strip->InteractiveOff();
    window->AddRenderer(legend_strip);
    inset = vtkSmartPointer<vtkRenderer>::New();
    inset->SetViewport(split, 0.0, 1.0, 0.3);
    inset->SetLayer(1);
    inset->InteractiveOff();
    window->SetNumberOfLayers(2);
    window->AddRenderer(inset);
    status = vtkSmartPointer<vtkTextActor>::New();
    status->GetTextProperty()->SetFontSize(16);
    status->GetTextProperty()->SetColor(0.95, 0.95, 0.95);
    status->SetPosition(10, 10);
    renderer->AddViewProp(status);
    path_points = vtkSmartPointer<vtkPoints>::New();
    path = vtkSmartPointer<vtkPolyData>::New();
    path->SetPoints(path_points);
    path->SetLines(vtkSmartPointer<vtkCellArray>::New());
    auto path_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    path_mapper->SetInputData(path);
    path_actor = vtkSmartPointer<vtkActor>::New();
    path_actor->SetMapper(path_mapper);
    path_actor->GetProperty()->SetColor(1.0, 0.85, 0.1);
    path_actor->GetProperty()->SetLineWidth(3);
    path_actor->GetProperty()->LightingOff();
    path_actor->SetVisibility(s.show_trajectory);
    renderer->AddActor(path_actor);
    updateStatus();
  }

  void updateStatus() {
    std::string text = "scan " + std::to_string(scan_number) + "   colour: " + request.mode;
    {
      std::lock_guard<std::mutex> lock(owner.mutex_);
      if (owner.paused_) text += "   PAUSED (space: resume, n: step)";
    }
    text += "   keys: 1-6 colouring, space pause, n step, k screenshot, r reset view";
    status->SetInput(text.c_str());
  }

  /// Applies what the pipeline posted; true when anything changed.
  bool apply(LiveUpdate& u) {
    for (auto& [b, mesh] : u.blocks) {
      Chunk& c = chunks[chunkKey(b, s.chunk_blocks)];
      if (mesh) {
        for (const MeshVertex& v : mesh->vertices) {
          z_lo = std::min(z_lo, v.z);
          z_hi = std::max(z_hi, v.z);
        }
        c.blocks[b] = mesh;
      } else {
        c.blocks.erase(b);
      }
      c.dirty = true;
    }
    if (!u.new_positions.empty()) {
      for (const Eigen::Vector3f& p : u.new_positions) path_points->InsertNextPoint(p.x(), p.y(), p.z());
      auto line = vtkSmartPointer<vtkCellArray>::New();
      const vtkIdType n = path_points->GetNumberOfPoints();
      line->InsertNextCell(n);
      for (vtkIdType i = 0; i < n; ++i) line->InsertCellPoint(i);
      path->SetLines(line);
      path_points->Modified();
      path->Modified();
    }
    if (u.scan && s.show_scan) showScan(*u.scan);
    if (u.frame && s.show_camera) showFrame(*u.frame);
    if (u.scan_number) scan_number = u.scan_number;
    rebuildDirtyChunks();
    updateStatus();
    if (follow && (!chunks.empty() || u.scan)) {
      double bounds[6];
      renderer->ComputeVisiblePropBounds(bounds);
      if (bounds[0] <= bounds[1]) view::placeCamera(*renderer, bounds, view::CameraPreset::Iso);
    }
    return true;
  }

  void rebuildDirtyChunks() {
    if (request.mode == "height" && z_lo <= z_hi) request.range = std::make_pair(double(z_lo), double(z_hi));
    else request.range.reset();
    for (auto it = chunks.begin(); it != chunks.end();) {
      Chunk& c = it->second;
      if (!c.dirty) {
        ++it;
        continue;
      }
      c.dirty = false;
      legend_dirty = true;
      if (c.blocks.empty()) {
        if (c.actor) renderer->RemoveActor(c.actor);
        it = chunks.erase(it);
        continue;
      }
      SemanticMesh joined;
      for (const auto& [b, m] : c.blocks) {
        const auto offset = static_cast<std::uint32_t>(joined.vertices.size());
        joined.vertices.insert(joined.vertices.end(), m->vertices.begin(), m->vertices.end());
        for (auto f : m->faces) joined.faces.push_back({{f[0] + offset, f[1] + offset, f[2] + offset}});
      }
      const view::ViewData data = view::viewDataFromMesh(joined, "live mesh");
      const view::Colouring colouring = view::colourVertices(data, request);
      c.counts.counts = colouring.counts;
      c.counts.instance_classes = colouring.instance_classes;
      vtkSmartPointer<vtkPolyData> poly = view::makePolyData(data, colouring.colours);
      if (!c.actor) {
        c.actor = view::makeActor(poly, false, s.point_size);
        renderer->AddActor(c.actor);
      } else {
        static_cast<vtkPolyDataMapper*>(c.actor->GetMapper())->SetInputData(poly);
      }
      ++it;
    }
    if (legend_dirty) updateLegend();
  }

  void updateLegend() {
    legend_dirty = false;
    view::Colouring c;
    c.title = request.mode;
    const bool scalar = request.mode == "s_sem" || request.mode == "s_geom" || request.mode == "height";
    if (scalar) {
      c.scalar = true;
      c.lo = request.range ? request.range->first : 0.0;
      c.hi = request.range ? request.range->second : 1.0;
    } else {
      for (const auto& [key, chunk] : chunks) view::addCounts(chunk.counts, c);
      view::fillLegend(request, c);
    }
    if (legend) legend_strip->RemoveViewProp(legend);
    legend = view::makeLegend(c);
    if (legend) legend_strip->AddViewProp(legend);
  }

  void setMode(const std::string& mode) {
    request.mode = mode;
    {
      std::lock_guard<std::mutex> lock(owner.mutex_);
      owner.mode_ = mode;
    }
    for (auto& [key, c] : chunks) c.dirty = true;
    rebuildDirtyChunks();
    updateStatus();
  }

  /// One timer period: close if asked, apply the pipeline's updates, render when
  /// something changed, take a requested screenshot.
  void tick() {
    if (owner.close_request_) {
      interactor->TerminateApp();
      return;
    }
    std::string request;
    std::vector<char> typed;
    {
      std::lock_guard<std::mutex> lock(owner.mutex_);
      request = owner.screenshot_request_;
      typed.swap(owner.typed_);
    }
    for (char k : typed)
      if (on_key) on_key(k);
    if (!typed.empty()) window->Render();
    // Updates wait in the mailbox (merged) until the next frame is due: frames are spaced
    // by 1 / max_fps, and by cost * (1 / render_share - 1) after a frame that took `cost`
    // (software OpenGL draws a large map slowly, a GPU quickly), so drawing takes at most
    // that share of the time. A screenshot
    // takes everything posted before it was asked for.
    const auto now = std::chrono::steady_clock::now();
    LiveUpdate u;
    if ((now >= next_frame || !request.empty()) && owner.mailbox_.take(u)) {
      apply(u);
      window->Render();
      ++owner.frames_;
      const auto end = std::chrono::steady_clock::now();
      const double cost = std::chrono::duration<double>(end - now).count();
      const double gap = std::max(1.0 / s.max_fps, cost * (1.0 / s.render_share - 1.0));
      next_frame = end + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(gap));
    }
    if (request.empty()) return;
    std::string error;
    try {
      view::writeWindowPng(*window, request);
    } catch (const std::exception& e) {
      error = e.what();
    }
    {
      std::lock_guard<std::mutex> lock(owner.mutex_);
      owner.screenshot_request_.clear();
      owner.screenshot_error_ = error;
      owner.screenshot_done_ = true;
    }
    owner.cv_.notify_all();
  }

  void showScan(const view::ViewData& scan) {
    view::ColourRequest r = request;
    r.mode = "label";
    const view::Colouring c = view::colourVertices(scan, r);
    vtkSmartPointer<vtkPolyData> poly = view::makePolyData(scan, c.colours);
    if (!scan_actor) {
      scan_actor = view::makeActor(poly, true, s.point_size);
      scan_actor->GetProperty()->LightingOff();
      renderer->AddActor(scan_actor);
    } else {
      static_cast<vtkPolyDataMapper*>(scan_actor->GetMapper())->SetInputData(poly);
    }
  }

  void showFrame(const LabelledFrame& f) {
    static const ClassTable ade = ClassTable::ade20k();
    vtkSmartPointer<vtkImageData> img = insetImage(f, s.classes ? *s.classes : ade);
    if (!img) return;
    if (!image_actor) {
      image_actor = vtkSmartPointer<vtkImageActor>::New();
      inset->AddActor(image_actor);
    }
    image_actor->GetMapper()->SetInputData(img);
    inset->ResetCamera();
    inset->GetActiveCamera()->ParallelProjectionOn();
    inset->ResetCamera();
  }
};

namespace {

/// Keys of the live window, taken before VTK's own.
class LiveKeys : public vtkInteractorStyleTrackballCamera {
 public:
  static LiveKeys* New();
  vtkTypeMacro(LiveKeys, vtkInteractorStyleTrackballCamera)
  std::function<bool(char)> handler;
  void OnChar() override {
    if (handler && handler(this->Interactor->GetKeyCode())) {
      this->Interactor->Render();
      return;
    }
    vtkInteractorStyleTrackballCamera::OnChar();
  }
};
vtkStandardNewMacro(LiveKeys)

class FunctionCommand : public vtkCommand {
 public:
  static FunctionCommand* New() { return new FunctionCommand; }
  std::function<void()> body;
  void Execute(vtkObject*, unsigned long, void*) override {
    if (body) body();
  }
};

}  // namespace

LiveViewer::LiveViewer(const ViewerSettings& settings) : settings_(settings), mode_(settings.colour) {
  if (!view::displayOpens())
    throw DataError("vtk_viewer", std::string("the live view needs an X display and ") +
                                      (std::getenv("DISPLAY") ? "$DISPLAY does not open" : "$DISPLAY is not set") +
                                      " (for pictures without a screen: semesh view FILE --screenshot out.png)");
  thread_ = std::thread([this] { run(); });
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait(lock, [this] { return started_ || closed_; });
  if (!start_error_.empty()) {
    lock.unlock();
    thread_.join();
    throw DataError("vtk_viewer", start_error_);
  }
}

LiveViewer::~LiveViewer() {
  close_request_ = true;
  if (thread_.joinable()) thread_.join();
}

void LiveViewer::run() {
  // The window must never take CPU the pipeline needs: the render thread (and the threads
  // a software OpenGL such as Mesa's llvmpipe starts from it, which inherit this) runs
  // under SCHED_IDLE, so it draws only in the time the pipeline leaves idle. A low nice
  // value was not enough: each wake-up of a pipeline thread still waited for the
  // renderer's time slice.
  // VTK's own threading (vtkSMPTools) runs on TBB in Debian's build; worker threads TBB
  // started from this thread would inherit its idle priority and then serve the
  // pipeline's parallel loops too, leaving the run on one core. VTK work on this thread
  // therefore stays sequential.
  vtkSMPTools::SetBackend("Sequential");
  sched_param idle{};
  if (sched_setscheduler(0, SCHED_IDLE, &idle) != 0) setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19);
  std::unique_ptr<Scene> scene;
  try {
    scene = std::make_unique<Scene>(*this);
    scene->interactor = vtkSmartPointer<vtkRenderWindowInteractor>::New();
    scene->interactor->SetRenderWindow(scene->window);
    auto keys = vtkSmartPointer<LiveKeys>::New();
    Scene* sc = scene.get();
    int shots = 0;
    sc->on_key = [this, sc, &shots](char key) {
      if (key >= '1' && key <= '6') {
        sc->setMode(liveModes()[static_cast<std::size_t>(key - '1')]);
      } else if (key == ' ') {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          paused_ = !paused_;
        }
        cv_.notify_all();
        sc->updateStatus();
      } else if (key == 'n') {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          paused_ = true;
          ++steps_;
        }
        cv_.notify_all();
        sc->updateStatus();
      } else if (key == 'k') {
        const std::string file = settings_.screenshot_dir + "/view_" + std::to_string(++shots) + ".png";
        try {
          view::writeWindowPng(*sc->window, file);
        } catch (const std::exception&) {
        }
      } else {
        return false;
      }
      return true;
    };
    keys->handler = sc->on_key;
    scene->interactor->SetInteractorStyle(keys);
    scene->interactor->Initialize();
    // A short tick for requests (screenshot, close); frames follow max_fps.
    scene->interactor->CreateRepeatingTimer(20);
    auto stop_following = vtkSmartPointer<FunctionCommand>::New();
    stop_following->body = [sc] { sc->follow = false; };
    keys->AddObserver(vtkCommand::StartInteractionEvent, stop_following);
    auto tick = vtkSmartPointer<FunctionCommand>::New();
    tick->body = [sc] { sc->tick(); };
    scene->interactor->AddObserver(vtkCommand::TimerEvent, tick);
    scene->window->Render();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      started_ = true;
    }
    cv_.notify_all();
    scene->interactor->Start();
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    start_error_ = e.what();
  }
  if (scene && scene->window) scene->window->Finalize();
  scene.reset();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    paused_ = false;
  }
  cv_.notify_all();
}

void LiveViewer::pressKey(char key) {
  std::lock_guard<std::mutex> lock(mutex_);
  typed_.push_back(key);
}

void LiveViewer::waitWhilePaused(const std::atomic<bool>* stop) {
  std::unique_lock<std::mutex> lock(mutex_);
  while (paused_ && !closed_ && !(stop && *stop)) {
    if (steps_ > 0) {
      --steps_;
      return;
    }
    cv_.wait_for(lock, std::chrono::milliseconds(100));
  }
}

void LiveViewer::screenshot(const std::string& png) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (closed_) throw DataError(png, "the viewer window was closed before the picture was taken");
  screenshot_request_ = png;
  screenshot_done_ = false;
  cv_.wait(lock, [this] { return screenshot_done_ || closed_; });
  if (!screenshot_done_) throw DataError(png, "the viewer window was closed before the picture was taken");
  if (!screenshot_error_.empty()) throw DataError(png, screenshot_error_);
}

void LiveViewer::waitUntilClosed(const std::atomic<bool>* stop) {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!closed_ && !(stop && *stop)) cv_.wait_for(lock, std::chrono::milliseconds(100));
}

}  // namespace semesh::live
