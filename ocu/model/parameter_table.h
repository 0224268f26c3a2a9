#pragma once
// The agent's parameters as a table for the parameters panel: name, value, unit, range, and the
// state of the operator's last edit of each (sending, refused with the reason, accepted). An edit
// is checked against the parameter's type and range before it goes out, so an impossible value
// never reaches the agent; the agent may still refuse a value that is in range (it must hold
// together with the others, or not be settable in flight), and then says why. Qt Core only.

#include <QAbstractTableModel>
#include <QString>
#include <map>
#include <string>
#include <vector>

#include "ocu/model/link_client.h"
#include "shared/protocol/messages.h"

namespace kestrel::ocu::model {

class ParameterTable : public QAbstractTableModel {
  Q_OBJECT

 public:
  enum Column { kName = 0, kValue, kUnit, kRange, kStatus, kColumnCount };
  // What became of the operator's last edit of a parameter.
  enum class EditState { kNone, kSending, kAccepted, kRefused };

  // Follows link's parameter list and answers; link must outlive the table.
  explicit ParameterTable(LinkClient* link, QObject* parent = nullptr);

  int rowCount(const QModelIndex& parent = QModelIndex()) const override;
  int columnCount(const QModelIndex& parent = QModelIndex()) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  QVariant headerData(int section, Qt::Orientation orientation,
                      int role = Qt::DisplayRole) const override;
  Qt::ItemFlags flags(const QModelIndex& index) const override;
  // Editing the value column sends a ParamSet (after the local check); returns false, with the
  // row's state refused and the reason, when the value is not the parameter's type or range.
  bool setData(const QModelIndex& index, const QVariant& value, int role = Qt::EditRole) override;

  // Checks value against p's type and range: "" when it may be sent, else why not.
  static QString CheckValue(const protocol::ParamInfo& p, double value);

  // The row of a parameter, -1 when unknown.
  int RowOf(const QString& name) const;
  // The parameter in a row.
  const protocol::ParamInfo& ParamAt(int row) const;
  EditState StateAt(int row) const;
  // The reason of a refusal (local or the agent's), empty otherwise.
  QString ReasonAt(int row) const;

 Q_SIGNALS:
  // An edit was refused (locally or by the agent), for a status line.
  void editRefused(const QString& name, const QString& reason);

 private:
  struct Edit {
    EditState state = EditState::kNone;
    double value = 0;
    QString reason;
  };

  void Reload();
  void OnAnswer(const QString& name, double value, bool accepted, const QString& reason);
  void SetEdit(const std::string& name, const Edit& edit);

  LinkClient* const link_;
  std::vector<protocol::ParamInfo> params_;  // sorted by name
  std::map<std::string, Edit> edits_;
};

}  // namespace kestrel::ocu::model
