# The paper's Tables 3-4: the vertical pair of orifices fed at 4, 6 and 8 bar (400, 600,
# 800.5 kPa absolute, its CFD inlets) at 2000, 4000 and 6000 rpm; an impact every 2 s for
# free decays beside the ambient response.  hgb-campaign run campaigns/paper_tables_3_4.yaml --out OUT
steps:
  - {label: 4 bar 2000 rpm, speed_rpm: 2000, strategy: vertical@400000, settle_s: 3, dwell_s: 40}
  - {label: 4 bar 4000 rpm, speed_rpm: 4000, strategy: vertical@400000, settle_s: 3, dwell_s: 40}
  - {label: 4 bar 6000 rpm, speed_rpm: 6000, strategy: vertical@400000, settle_s: 3, dwell_s: 40}
  - {label: 6 bar 2000 rpm, speed_rpm: 2000, strategy: vertical@600000, settle_s: 3, dwell_s: 40}
  - {label: 6 bar 4000 rpm, speed_rpm: 4000, strategy: vertical@600000, settle_s: 3, dwell_s: 40}
  - {label: 6 bar 6000 rpm, speed_rpm: 6000, strategy: vertical@600000, settle_s: 3, dwell_s: 40}
  - {label: 8 bar 2000 rpm, speed_rpm: 2000, strategy: vertical@800500, settle_s: 3, dwell_s: 40}
  - {label: 8 bar 4000 rpm, speed_rpm: 4000, strategy: vertical@800500, settle_s: 3, dwell_s: 40}
  - {label: 8 bar 6000 rpm, speed_rpm: 6000, strategy: vertical@800500, settle_s: 3, dwell_s: 40}
