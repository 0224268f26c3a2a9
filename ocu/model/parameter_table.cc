#include "ocu/model/parameter_table.h"

#include <cmath>

namespace kestrel::ocu::model {
namespace {

QString FormatValue(const protocol::ParamInfo& p, double value) {
  switch (p.type) {
    case protocol::ParamType::kInt:
      return QString::number(static_cast<long long>(std::llround(value)));
    case protocol::ParamType::kBool:
      return value != 0 ? QStringLiteral("on") : QStringLiteral("off");
    case protocol::ParamType::kDouble:
      break;
  }
  return QString::number(value, 'g', 6);
}

}  // namespace

ParameterTable::ParameterTable(LinkClient* link, QObject* parent)
    : QAbstractTableModel(parent), link_(link) {
  connect(link_, &LinkClient::paramsChanged, this, &ParameterTable::Reload);
  connect(link_, &LinkClient::paramAnswered, this, &ParameterTable::OnAnswer);
  Reload();
}

QString ParameterTable::CheckValue(const protocol::ParamInfo& p, double value) {
  if (!std::isfinite(value)) return QStringLiteral("not a number");
  if (p.type == protocol::ParamType::kInt && value != std::round(value)) {
    return QStringLiteral("must be a whole number");
  }
  if (p.type == protocol::ParamType::kBool && value != 0 && value != 1) {
    return QStringLiteral("must be on or off");
  }
  if (value < p.min || value > p.max) {
    return QStringLiteral("outside its range [%1, %2]")
        .arg(FormatValue(p, p.min), FormatValue(p, p.max));
  }
  return QString();
}

void ParameterTable::Reload() {
  beginResetModel();
  params_.clear();
  for (const auto& [name, info] : link_->params()) params_.push_back(info);  // std::map: sorted
  endResetModel();
}

int ParameterTable::rowCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : static_cast<int>(params_.size());
}

int ParameterTable::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : kColumnCount;
}

int ParameterTable::RowOf(const QString& name) const {
  const std::string n = name.toStdString();
  for (size_t i = 0; i < params_.size(); ++i) {
    if (params_[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

const protocol::ParamInfo& ParameterTable::ParamAt(int row) const {
  return params_.at(static_cast<size_t>(row));
}

ParameterTable::EditState ParameterTable::StateAt(int row) const {
  const auto it = edits_.find(ParamAt(row).name);
  return it == edits_.end() ? EditState::kNone : it->second.state;
}

QString ParameterTable::ReasonAt(int row) const {
  const auto it = edits_.find(ParamAt(row).name);
  return it == edits_.end() ? QString() : it->second.reason;
}

QVariant ParameterTable::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= rowCount()) return {};
  const protocol::ParamInfo& p = ParamAt(index.row());
  const auto edit = edits_.find(p.name);
  const EditState state = edit == edits_.end() ? EditState::kNone : edit->second.state;
  if (role == Qt::ToolTipRole) {
    QString tip = QString::fromStdString(p.description);
    if (!p.settable_in_flight) tip += QStringLiteral(" (not settable in flight)");
    if (state == EditState::kRefused) tip += QStringLiteral("\nRefused: ") + edit->second.reason;
    return tip;
  }
  if (role == Qt::EditRole && index.column() == kValue) return p.value;
  if (role != Qt::DisplayRole) return {};
  switch (index.column()) {
    case kName:
      return QString::fromStdString(p.name);
    case kValue:
      return FormatValue(p, p.value);
    case kUnit:
      return QString::fromStdString(p.unit);
    case kRange:
      return p.type == protocol::ParamType::kBool
                 ? QStringLiteral("off / on")
                 : QStringLiteral("%1 … %2").arg(FormatValue(p, p.min), FormatValue(p, p.max));
    case kStatus:
      switch (state) {
        case EditState::kNone:
          return p.settable_in_flight ? QString() : QStringLiteral("on the ground only");
        case EditState::kSending:
          return QStringLiteral("sending %1…").arg(FormatValue(p, edit->second.value));
        case EditState::kAccepted:
          return QStringLiteral("set");
        case EditState::kRefused:
          return QStringLiteral("refused: ") + edit->second.reason;
      }
  }
  return {};
}

QVariant ParameterTable::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal || role != Qt::DisplayRole) return {};
  switch (section) {
    case kName:
      return QStringLiteral("Parameter");
    case kValue:
      return QStringLiteral("Value");
    case kUnit:
      return QStringLiteral("Unit");
    case kRange:
      return QStringLiteral("Range");
    case kStatus:
      return QStringLiteral("Status");
  }
  return {};
}

Qt::ItemFlags ParameterTable::flags(const QModelIndex& index) const {
  Qt::ItemFlags f = QAbstractTableModel::flags(index);
  if (index.isValid() && index.column() == kValue) f |= Qt::ItemIsEditable;
  return f;
}

bool ParameterTable::setData(const QModelIndex& index, const QVariant& value, int role) {
  if (!index.isValid() || index.column() != kValue || role != Qt::EditRole) return false;
  const protocol::ParamInfo& p = ParamAt(index.row());
  bool ok = false;
  const double v = value.toDouble(&ok);
  const QString problem = ok ? CheckValue(p, v) : QStringLiteral("not a number");
  if (!problem.isEmpty()) {
    SetEdit(p.name, Edit{EditState::kRefused, v, problem});
    Q_EMIT editRefused(QString::fromStdString(p.name), problem);
    return false;
  }
  SetEdit(p.name, Edit{EditState::kSending, v, QString()});
  link_->setParam(QString::fromStdString(p.name), v);
  return true;
}

void ParameterTable::OnAnswer(const QString& name, double value, bool accepted,
                              const QString& reason) {
  // The link says "refused: why"; the status column says "refused" itself.
  QString why = reason;
  if (why.startsWith(QStringLiteral("refused: "))) why = why.mid(9);
  SetEdit(name.toStdString(),
          Edit{accepted ? EditState::kAccepted : EditState::kRefused, value, why});
  if (!accepted) Q_EMIT editRefused(name, why);
}

void ParameterTable::SetEdit(const std::string& name, const Edit& edit) {
  edits_[name] = edit;
  for (size_t i = 0; i < params_.size(); ++i) {
    if (params_[i].name != name) continue;
    Q_EMIT dataChanged(index(static_cast<int>(i), 0), index(static_cast<int>(i), kColumnCount - 1));
  }
}

}  // namespace kestrel::ocu::model
