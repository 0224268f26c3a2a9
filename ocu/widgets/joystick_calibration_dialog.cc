#include "ocu/widgets/joystick_calibration_dialog.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QProgressBar>
#include <QPushButton>
#include <QStackedWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "ocu/input/joystick_settings.h"

namespace kestrel::ocu::widgets {
namespace {

using input::JoystickAction;
using input::JoystickChannel;

constexpr int kRestSamples = 20;  // averaged for the centre: 0.2 s of polls
// A side that moved less than this during the extents step was not moved at all: it keeps SDL's
// full range rather than becoming unusable.
constexpr int kMinTravelRaw = 4000;
constexpr double kDebounceS = 0.03;

QString ChannelName(int channel) {
  switch (static_cast<JoystickChannel>(channel)) {
    case JoystickChannel::kForward:
      return QObject::tr("Forward");
    case JoystickChannel::kLeft:
      return QObject::tr("Left");
    case JoystickChannel::kUp:
      return QObject::tr("Up");
    case JoystickChannel::kYawRate:
      return QObject::tr("Yaw (CCW)");
  }
  return QString();
}

QProgressBar* MakeBar(QWidget* parent) {
  auto* bar = new QProgressBar(parent);
  bar->setRange(-1000, 1000);
  bar->setTextVisible(false);
  bar->setMinimumWidth(160);
  return bar;
}

}  // namespace

JoystickCalibrationDialog::JoystickCalibrationDialog(input::JoystickDevices* devices,
                                                     QSettings* settings,
                                                     input::JoystickTeleop* teleop, QWidget* parent)
    : QDialog(parent),
      devices_(devices),
      settings_(settings),
      teleop_(teleop),
      device_(devices->device()),
      debouncer_(Seconds(kDebounceS)) {
  setWindowTitle(tr("Joystick calibration: %1").arg(device_.name));
  if (teleop_) teleop_->SetEnabled(false);
  clock_.start();
  QString error;
  if (auto stored = input::LoadJoystickMapping(*settings_, device_.guid, device_.name, &error)) {
    mapping_ = *stored;
  } else {
    mapping_ = input::DefaultJoystickMapping(device_.game_controller, device_.axis_count);
  }
  mapping_.axes.resize(device_.axis_count);
  rest_samples_.resize(device_.axis_count);

  auto* layout = new QVBoxLayout(this);
  pages_ = new QStackedWidget(this);
  pages_->addWidget(BuildCentrePage());
  pages_->addWidget(BuildExtentsPage());
  pages_->addWidget(BuildAxesPage());
  pages_->addWidget(BuildButtonsPage());
  layout->addWidget(pages_);

  raw_bars_box_ = new QWidget(this);
  auto* raw_grid = new QGridLayout(raw_bars_box_);
  for (int i = 0; i < device_.axis_count; ++i) {
    raw_grid->addWidget(new QLabel(tr("Axis %1").arg(i), raw_bars_box_), i, 0);
    raw_bars_.push_back(MakeBar(raw_bars_box_));
    raw_grid->addWidget(raw_bars_.back(), i, 1);
  }
  layout->addWidget(raw_bars_box_);

  status_ = new QLabel(this);
  layout->addWidget(status_);
  auto* buttons = new QHBoxLayout;
  back_ = new QPushButton(tr("Back"), this);
  next_ = new QPushButton(tr("Next"), this);
  save_ = new QPushButton(tr("Save"), this);
  auto* cancel = new QPushButton(tr("Cancel"), this);
  // Enter must not advance: the operator's hands are on the joystick, not the keyboard.
  for (QPushButton* b : {back_, next_, save_, cancel}) b->setAutoDefault(false);
  buttons->addStretch();
  buttons->addWidget(back_);
  buttons->addWidget(next_);
  buttons->addWidget(save_);
  buttons->addWidget(cancel);
  layout->addLayout(buttons);
  connect(back_, &QPushButton::clicked, this, &JoystickCalibrationDialog::Back);
  connect(next_, &QPushButton::clicked, this, &JoystickCalibrationDialog::Next);
  connect(save_, &QPushButton::clicked, this, &JoystickCalibrationDialog::Save);
  connect(cancel, &QPushButton::clicked, this, &QDialog::reject);

  connect(devices_, &input::JoystickDevices::polled, this, &JoystickCalibrationDialog::OnPolled);
  connect(devices_, &input::JoystickDevices::deviceConnected, this,
          &JoystickCalibrationDialog::OnDeviceChanged);
  connect(devices_, &input::JoystickDevices::deviceDisconnected, this,
          &JoystickCalibrationDialog::OnDeviceChanged);
  ShowPage(kCentrePage);
  OnDeviceChanged();
}

JoystickCalibrationDialog::~JoystickCalibrationDialog() {
  if (teleop_) teleop_->SetEnabled(true);
}

QWidget* JoystickCalibrationDialog::BuildCentrePage() {
  auto* page = new QWidget(this);
  auto* layout = new QVBoxLayout(page);
  auto* text = new QLabel(tr("<b>1. Centre.</b> Let go of every stick and leave the joystick "
                             "still, then press Next."),
                          page);
  text->setWordWrap(true);
  layout->addWidget(text);
  return page;
}

QWidget* JoystickCalibrationDialog::BuildExtentsPage() {
  auto* page = new QWidget(this);
  auto* layout = new QVBoxLayout(page);
  auto* text = new QLabel(tr("<b>2. Extents.</b> Move every stick, throttle and trigger to both "
                             "of its ends, then press Next."),
                          page);
  text->setWordWrap(true);
  layout->addWidget(text);
  return page;
}

QWidget* JoystickCalibrationDialog::BuildAxesPage() {
  auto* page = new QWidget(this);
  auto* grid = new QGridLayout(page);
  auto* text = new QLabel(tr("<b>3. Axes.</b> Choose what each axis commands; the bar shows the "
                             "command it gives."),
                          page);
  text->setWordWrap(true);
  grid->addWidget(text, 0, 0, 1, 6);
  const QStringList headers{tr("Axis"),    tr("Output"),   tr("Commands"),
                            tr("Reverse"), tr("Deadband"), tr("Expo")};
  for (int c = 0; c < headers.size(); ++c) grid->addWidget(new QLabel(headers[c], page), 1, c);
  for (int i = 0; i < device_.axis_count; ++i) {
    const int row = i + 2;
    const input::AxisCalibration& axis = mapping_.axes[i];
    grid->addWidget(new QLabel(tr("Axis %1").arg(i), page), row, 0);
    shaped_bars_.push_back(MakeBar(page));
    grid->addWidget(shaped_bars_.back(), row, 1);

    auto* channel = new QComboBox(page);
    channel->setObjectName(QStringLiteral("channel_%1").arg(i));
    channel->addItem(tr("Nothing"), -1);
    for (int c = 0; c < input::kJoystickChannelCount; ++c) channel->addItem(ChannelName(c), c);
    const auto bound = std::find(mapping_.channel_axis.begin(), mapping_.channel_axis.end(), i);
    if (bound != mapping_.channel_axis.end())
      channel->setCurrentIndex(static_cast<int>(bound - mapping_.channel_axis.begin()) + 1);
    connect(channel, qOverload<int>(&QComboBox::currentIndexChanged), this, [this, i, channel] {
      // One axis per channel: taking a channel frees it from the axis that had it.
      for (int& axis : mapping_.channel_axis) {
        if (axis == i) axis = -1;
      }
      const int c = channel->currentData().toInt();
      if (c < 0) return;
      const int previous = mapping_.channel_axis[c];
      mapping_.channel_axis[c] = i;
      if (previous >= 0 && previous != i) {
        const QSignalBlocker block(channels_[previous]);
        channels_[previous]->setCurrentIndex(0);
      }
    });
    channels_.push_back(channel);
    grid->addWidget(channel, row, 2);

    auto* reversed = new QCheckBox(page);
    reversed->setObjectName(QStringLiteral("reversed_%1").arg(i));
    reversed->setChecked(axis.reversed);
    connect(reversed, &QCheckBox::toggled, this,
            [this, i](bool on) { mapping_.axes[i].reversed = on; });
    reversed_.push_back(reversed);
    grid->addWidget(reversed, row, 3);

    auto* deadband = new QDoubleSpinBox(page);
    deadband->setObjectName(QStringLiteral("deadband_%1").arg(i));
    deadband->setRange(0, 90);
    deadband->setSuffix(QStringLiteral(" %"));
    deadband->setValue(axis.deadband * 100);
    connect(deadband, qOverload<double>(&QDoubleSpinBox::valueChanged), this,
            [this, i](double percent) { mapping_.axes[i].deadband = percent / 100; });
    deadbands_.push_back(deadband);
    grid->addWidget(deadband, row, 4);

    auto* expo = new QDoubleSpinBox(page);
    expo->setObjectName(QStringLiteral("expo_%1").arg(i));
    expo->setRange(0, 1);
    expo->setSingleStep(0.1);
    expo->setValue(axis.expo);
    connect(expo, qOverload<double>(&QDoubleSpinBox::valueChanged), this,
            [this, i](double value) { mapping_.axes[i].expo = value; });
    expos_.push_back(expo);
    grid->addWidget(expo, row, 5);
  }
  return page;
}

QWidget* JoystickCalibrationDialog::BuildButtonsPage() {
  auto* page = new QWidget(this);
  auto* layout = new QVBoxLayout(page);
  button_prompt_ = new QLabel(page);
  button_prompt_->setObjectName(QStringLiteral("button_prompt"));
  layout->addWidget(button_prompt_);
  button_list_ = new QListWidget(page);
  connect(button_list_, &QListWidget::currentRowChanged, this, [this](int row) {
    if (row < 0) return;
    current_action_ = row;
    RefreshButtonList();
  });
  layout->addWidget(button_list_);
  auto* row = new QHBoxLayout;
  auto* skip = new QPushButton(tr("Skip"), page);
  auto* clear = new QPushButton(tr("No button"), page);
  skip->setAutoDefault(false);
  clear->setAutoDefault(false);
  connect(skip, &QPushButton::clicked, this, &JoystickCalibrationDialog::AdvanceAction);
  connect(clear, &QPushButton::clicked, this, [this] { BindCurrentAction(-1); });
  row->addWidget(skip);
  row->addWidget(clear);
  row->addStretch();
  layout->addLayout(row);
  return page;
}

JoystickCalibrationDialog::Page JoystickCalibrationDialog::page() const {
  return static_cast<Page>(pages_->currentIndex());
}

void JoystickCalibrationDialog::ShowPage(int page) {
  pages_->setCurrentIndex(page);
  raw_bars_box_->setVisible(page == kCentrePage || page == kExtentsPage);
  back_->setEnabled(page > kCentrePage);
  next_->setVisible(page < kButtonsPage);
  save_->setVisible(page == kButtonsPage);
  if (page == kCentrePage) {
    for (auto& samples : rest_samples_) samples.clear();
  } else if (page == kExtentsPage) {
    seen_min_.assign(device_.axis_count, input::kAxisRawMax);
    seen_max_.assign(device_.axis_count, input::kAxisRawMin);
  } else if (page == kButtonsPage) {
    current_action_ = 0;
    RefreshButtonList();
  }
}

void JoystickCalibrationDialog::Next() {
  if (page() == kCentrePage) TakeCentre();
  if (page() == kExtentsPage) TakeExtents();
  if (page() < kButtonsPage) ShowPage(page() + 1);
}

void JoystickCalibrationDialog::Back() {
  if (page() > kCentrePage) ShowPage(page() - 1);
}

void JoystickCalibrationDialog::TakeCentre() {
  for (int i = 0; i < device_.axis_count; ++i) {
    const std::vector<int>& samples = rest_samples_[i];
    if (samples.empty()) continue;  // no poll since the page opened: keep the stored centre
    const double sum = std::accumulate(samples.begin(), samples.end(), 0.0);
    mapping_.axes[i].centre_raw = static_cast<int>(std::lround(sum / samples.size()));
  }
}

void JoystickCalibrationDialog::TakeExtents() {
  for (int i = 0; i < device_.axis_count; ++i) {
    input::AxisCalibration& axis = mapping_.axes[i];
    const bool moved_up = seen_max_[i] - axis.centre_raw >= kMinTravelRaw;
    const bool moved_down = axis.centre_raw - seen_min_[i] >= kMinTravelRaw;
    axis.max_raw = moved_up ? seen_max_[i] : input::kAxisRawMax;
    // An axis resting at one end (a throttle, a trigger) has no travel below its centre.
    axis.min_raw = moved_down ? seen_min_[i] : (moved_up ? axis.centre_raw : input::kAxisRawMin);
  }
}

void JoystickCalibrationDialog::OnDeviceChanged() {
  const bool present = devices_->present() && devices_->device().guid == device_.guid &&
                       devices_->device().name == device_.name;
  status_->setText(present ? QString() : tr("The joystick is disconnected."));
  save_->setEnabled(present);
  next_->setEnabled(present);
  debouncer_.Reset();
}

void JoystickCalibrationDialog::SetBar(QProgressBar* bar, double value) {
  bar->setValue(static_cast<int>(std::lround(std::clamp(value, -1.0, 1.0) * 1000)));
}

void JoystickCalibrationDialog::OnPolled() {
  if (!save_->isEnabled()) return;  // another device, or none
  const std::vector<int>& axes = devices_->axes();
  const int count = std::min<int>(axes.size(), device_.axis_count);
  for (int i = 0; i < count; ++i) {
    SetBar(raw_bars_[i], axes[i] >= 0 ? axes[i] / double(input::kAxisRawMax)
                                      : axes[i] / -double(input::kAxisRawMin));
    switch (page()) {
      case kCentrePage: {
        std::vector<int>& samples = rest_samples_[i];
        samples.push_back(axes[i]);
        if (samples.size() > static_cast<size_t>(kRestSamples)) samples.erase(samples.begin());
        break;
      }
      case kExtentsPage:
        seen_min_[i] = std::min(seen_min_[i], axes[i]);
        seen_max_[i] = std::max(seen_max_[i], axes[i]);
        break;
      case kAxesPage:
        SetBar(shaped_bars_[i], input::ShapeAxis(axes[i], mapping_.axes[i]));
        break;
      case kButtonsPage:
        break;
    }
  }
  const auto pressed =
      debouncer_.Update(devices_->buttons(), Seconds(clock_.nsecsElapsed() * 1e-9));
  if (page() == kButtonsPage && !pressed.empty()) BindCurrentAction(pressed.front());
}

void JoystickCalibrationDialog::BindCurrentAction(int button) {
  if (current_action_ < 0) return;
  mapping_.action_button[current_action_] = button;
  AdvanceAction();
}

void JoystickCalibrationDialog::AdvanceAction() {
  if (current_action_ >= 0) ++current_action_;
  if (current_action_ >= input::kJoystickActionCount) current_action_ = -1;
  RefreshButtonList();
}

void JoystickCalibrationDialog::RefreshButtonList() {
  const QSignalBlocker block(button_list_);
  button_list_->clear();
  for (int a = 0; a < input::kJoystickActionCount; ++a) {
    const int button = mapping_.action_button[a];
    const QString name = tr(input::DisplayName(static_cast<JoystickAction>(a)));
    button_list_->addItem(button < 0 ? tr("%1: no button").arg(name)
                                     : tr("%1: button %2").arg(name).arg(button));
  }
  button_list_->setCurrentRow(current_action_);
  button_prompt_->setText(
      current_action_ < 0
          ? tr("<b>4. Buttons.</b> All done: press Save, or pick an action to change it.")
          : tr("<b>4. Buttons.</b> Press the button for <b>%1</b> (Skip keeps the current one).")
                .arg(tr(input::DisplayName(static_cast<JoystickAction>(current_action_)))));
}

bool JoystickCalibrationDialog::Save() {
  if (!save_->isEnabled()) return false;
  input::SaveJoystickMapping(*settings_, device_.guid, device_.name, mapping_);
  settings_->sync();
  if (teleop_) teleop_->ReloadMapping();
  Q_EMIT mappingSaved();
  accept();
  return true;
}

}  // namespace kestrel::ocu::widgets
