#include "ocu/widgets/parameters_panel.h"

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QPushButton>
#include <QSpinBox>
#include <QStyledItemDelegate>
#include <QVBoxLayout>
#include <cmath>
#include <limits>

namespace kestrel::ocu::widgets {
namespace {

// Editors bounded by the parameter's range, so a typed value cannot leave it.
class RangeDelegate : public QStyledItemDelegate {
 public:
  RangeDelegate(model::ParameterTable* table, QSortFilterProxyModel* proxy, QObject* parent)
      : QStyledItemDelegate(parent), table_(table), proxy_(proxy) {}

  QWidget* createEditor(QWidget* parent, const QStyleOptionViewItem&,
                        const QModelIndex& index) const override {
    const protocol::ParamInfo& p = table_->ParamAt(proxy_->mapToSource(index).row());
    switch (p.type) {
      case protocol::ParamType::kBool:
        return new QCheckBox(parent);
      case protocol::ParamType::kInt: {
        auto* box = new QSpinBox(parent);
        const double lo = std::max(p.min, static_cast<double>(std::numeric_limits<int>::min()));
        const double hi = std::min(p.max, static_cast<double>(std::numeric_limits<int>::max()));
        box->setRange(static_cast<int>(lo), static_cast<int>(hi));
        return box;
      }
      case protocol::ParamType::kDouble: {
        auto* box = new QDoubleSpinBox(parent);
        box->setDecimals(4);
        box->setRange(p.min, p.max);
        // A step of about a hundredth of the range, at least the last decimal.
        box->setSingleStep(std::max(
            1e-4, std::pow(10.0, std::floor(std::log10(std::max(1e-4, (p.max - p.min) / 100))))));
        return box;
      }
    }
    return nullptr;
  }

  void setEditorData(QWidget* editor, const QModelIndex& index) const override {
    const double v = index.data(Qt::EditRole).toDouble();
    if (auto* c = qobject_cast<QCheckBox*>(editor)) c->setChecked(v != 0);
    if (auto* s = qobject_cast<QSpinBox*>(editor)) s->setValue(static_cast<int>(std::lround(v)));
    if (auto* d = qobject_cast<QDoubleSpinBox*>(editor)) d->setValue(v);
  }

  void setModelData(QWidget* editor, QAbstractItemModel* model,
                    const QModelIndex& index) const override {
    double v = 0;
    if (auto* c = qobject_cast<QCheckBox*>(editor)) v = c->isChecked() ? 1 : 0;
    if (auto* s = qobject_cast<QSpinBox*>(editor)) v = s->value();
    if (auto* d = qobject_cast<QDoubleSpinBox*>(editor)) v = d->value();
    model->setData(index, v, Qt::EditRole);
  }

 private:
  model::ParameterTable* const table_;
  QSortFilterProxyModel* const proxy_;
};

}  // namespace

ParametersPanel::ParametersPanel(model::ParameterTable* table, model::LinkClient* link,
                                 QWidget* parent)
    : QWidget(parent), table_(table) {
  proxy_ = new QSortFilterProxyModel(this);
  proxy_->setSourceModel(table_);
  proxy_->setFilterKeyColumn(model::ParameterTable::kName);
  proxy_->setFilterCaseSensitivity(Qt::CaseInsensitive);

  filter_ = new QLineEdit(this);
  filter_->setPlaceholderText(QStringLiteral("Filter (e.g. collision.)"));
  filter_->setClearButtonEnabled(true);
  connect(filter_, &QLineEdit::textChanged, proxy_, &QSortFilterProxyModel::setFilterFixedString);
  auto* refresh = new QPushButton(QStringLiteral("Refresh"), this);
  connect(refresh, &QPushButton::clicked, link, &model::LinkClient::requestParams);

  view_ = new QTableView(this);
  view_->setModel(proxy_);
  view_->setItemDelegateForColumn(model::ParameterTable::kValue,
                                  new RangeDelegate(table_, proxy_, view_));
  view_->setEditTriggers(QAbstractItemView::DoubleClicked | QAbstractItemView::EditKeyPressed |
                         QAbstractItemView::SelectedClicked);
  view_->setSelectionBehavior(QAbstractItemView::SelectRows);
  view_->verticalHeader()->hide();
  view_->horizontalHeader()->setStretchLastSection(true);
  view_->setAlternatingRowColors(true);

  refusal_ = new QLabel(this);
  refusal_->setWordWrap(true);
  refusal_->setStyleSheet(QStringLiteral("color: #d32f2f;"));
  connect(table_, &model::ParameterTable::editRefused, this,
          [this](const QString& name, const QString& reason) {
            refusal_->setText(name + QStringLiteral(" refused: ") + reason);
          });
  connect(link, &model::LinkClient::paramAnswered, this,
          [this](const QString&, double, bool accepted, const QString&) {
            if (accepted) refusal_->clear();
          });

  auto* top = new QHBoxLayout;
  top->addWidget(filter_, 1);
  top->addWidget(refresh);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addLayout(top);
  layout->addWidget(view_, 1);
  layout->addWidget(refusal_);
}

}  // namespace kestrel::ocu::widgets
