#include "ocu/widgets/replay_controls.h"

#include <QComboBox>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSlider>
#include <QTimer>
#include <chrono>

namespace kestrel::ocu::widgets {
namespace {

constexpr int kPollPeriodMs = 10;
constexpr double kSpeeds[] = {0.25, 0.5, 1.0, 2.0, 4.0, 8.0};

QString ClockText(Duration d) {
  const qint64 tenths = std::chrono::duration_cast<std::chrono::milliseconds>(d).count() / 100;
  return QStringLiteral("%1:%2.%3")
      .arg(tenths / 600, 2, 10, QLatin1Char('0'))
      .arg(tenths / 10 % 60, 2, 10, QLatin1Char('0'))
      .arg(tenths % 10);
}

int Milliseconds(Duration d) {
  return static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(d).count());
}

}  // namespace

ReplayControls::ReplayControls(std::unique_ptr<model::ReplayAgent> replay, const QString& file_path,
                               QWidget* parent)
    : QWidget(parent),
      replay_(std::move(replay)),
      timer_(new QTimer(this)),
      play_(new QPushButton(tr("Play"), this)),
      position_(new QSlider(Qt::Horizontal, this)),
      time_(new QLabel(this)),
      speed_(new QComboBox(this)),
      file_(new QLabel(QFileInfo(file_path).fileName(), this)) {
  const auto start = std::chrono::steady_clock::now();
  clock_ = [start] {
    return std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - start);
  };
  play_->setObjectName(QStringLiteral("replayPlay"));
  position_->setObjectName(QStringLiteral("replayPosition"));
  time_->setObjectName(QStringLiteral("replayTime"));
  speed_->setObjectName(QStringLiteral("replaySpeed"));
  file_->setObjectName(QStringLiteral("replayFile"));
  file_->setToolTip(file_path);
  position_->setRange(0, Milliseconds(replay_->duration()));
  position_->setSingleStep(100);
  position_->setPageStep(10000);
  for (double s : kSpeeds) speed_->addItem(QStringLiteral("%1×").arg(s), s);
  speed_->setCurrentIndex(speed_->findData(1.0));

  auto* layout = new QHBoxLayout(this);
  layout->addWidget(play_);
  layout->addWidget(position_, 1);
  layout->addWidget(time_);
  layout->addWidget(speed_);
  layout->addWidget(file_);

  connect(play_, &QPushButton::clicked, this, &ReplayControls::togglePlay);
  connect(position_, &QSlider::valueChanged, this, &ReplayControls::SeekToSlider);
  connect(speed_, QOverload<int>::of(&QComboBox::currentIndexChanged), this,
          [this](int i) { replay_->SetSpeed(speed_->itemData(i).toDouble(), clock_()); });
  timer_->setTimerType(Qt::PreciseTimer);
  timer_->setInterval(kPollPeriodMs);
  connect(timer_, &QTimer::timeout, this, &ReplayControls::Poll);
  timer_->start();
  Refresh();
}

ReplayControls::~ReplayControls() = default;

void ReplayControls::SetPollingEnabled(bool enabled) {
  if (enabled) {
    timer_->start();
  } else {
    timer_->stop();
  }
}

void ReplayControls::Poll() {
  replay_->Poll(clock_());
  Refresh();
}

void ReplayControls::togglePlay() {
  if (replay_->playing()) {
    replay_->Pause(clock_());
  } else {
    replay_->Play(clock_());
  }
  Refresh();
}

void ReplayControls::SeekToSlider(int value_ms) {
  if (refreshing_) return;
  replay_->Seek(std::chrono::milliseconds(value_ms), clock_());
  Refresh();
}

QString ReplayControls::timeText() const {
  return ClockText(replay_->position()) + QStringLiteral(" / ") + ClockText(replay_->duration());
}

void ReplayControls::Refresh() {
  play_->setText(replay_->playing() ? tr("Pause") : tr("Play"));
  time_->setText(timeText());
  if (!position_->isSliderDown()) {  // the operator's drag wins over the replay's clock
    refreshing_ = true;
    position_->setValue(Milliseconds(replay_->position()));
    refreshing_ = false;
  }
}

}  // namespace kestrel::ocu::widgets
