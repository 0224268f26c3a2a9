#pragma once
// The agent's parameters, live: a filterable table (model::ParameterTable) whose values edit in
// place with an editor bounded by each parameter's range, a refresh button, and a line saying
// why the last edit was refused. No logic of its own beyond the editors.

#include <QLabel>
#include <QLineEdit>
#include <QSortFilterProxyModel>
#include <QTableView>
#include <QWidget>

#include "ocu/model/parameter_table.h"

namespace kestrel::ocu::widgets {

class ParametersPanel : public QWidget {
  Q_OBJECT

 public:
  // Shows table, which must outlive the panel; refresh asks link for the list.
  ParametersPanel(model::ParameterTable* table, model::LinkClient* link, QWidget* parent = nullptr);

  // The parts, for tests.
  QTableView* view() const { return view_; }
  QLineEdit* filter() const { return filter_; }
  QLabel* refusal() const { return refusal_; }
  QSortFilterProxyModel* proxy() const { return proxy_; }

 private:
  model::ParameterTable* const table_;
  QSortFilterProxyModel* proxy_;
  QTableView* view_;
  QLineEdit* filter_;
  QLabel* refusal_;
};

}  // namespace kestrel::ocu::widgets
