"""The paper's published classes (paper.py) and the table layout built on them (tables.py)."""
import json

from rail_mem_sim.report import tables
from rail_mem_sim.model import paper


def _cells(table, change=None):
    """Cells that copy the paper's classes, with ``change`` {case index: model class}."""
    change = change or {}
    return [{'amplitude_m': c.amplitude_m, 'speed_m_s': c.speed_m_s,
             'stiffness_ratio': c.stiffness_ratio, 'jump_class': change.get(i, c.jump_class),
             'jump_count': 0, 'daf': 1.0, 'paper_class': c.jump_class}
            for i, c in enumerate(paper.TABLES[table])]


def test_published_grids_have_the_papers_shape():
    # Table 3: 3 amplitudes x 3 speeds; Table 5: 4 amplitudes x 5 stiffness ratios.
    assert len(paper.TABLE3) == 9 and len(paper.TABLE5) == 20
    assert {c.speed_m_s for c in paper.TABLE3} == {50.0, 70.0, 90.0}
    assert {c.stiffness_ratio for c in paper.TABLE5} == {1.0, 2.0, 4.0, 8.0, 16.0}


def test_lookup_returns_the_published_class():
    # Spot checks against the paper's text: the lone "2", the lone "1" and a moderate "S".
    assert paper.paper_class('table5', 1.0e-4, 90.0, 8.0) == '2'
    assert paper.paper_class('table5', 5.0e-4, 90.0, 4.0) == '1'
    assert paper.paper_class('table3', 0.002, 90.0, 1.0) == 'S'
    assert paper.paper_class('table3', 0.002, 70.0, 1.0) == '0'
    assert paper.paper_class('table5', 1.0e-4, 90.0, 3.0) is None


def test_match_count_counts_equal_classes_only():
    cells = _cells('table5', {0: '1', 8: 'S', 19: 'S'})  # 19 is already "S" in the paper
    assert tables.match_count(cells) == (18, 20)
    cells.append({**cells[0], 'stiffness_ratio': 3.0, 'paper_class': None})
    assert tables.match_count(cells) == (18, 20)  # an unpublished cell does not count


def test_json_document_shape():
    doc = tables.to_json(_cells('table3', {2: '2'}))
    assert set(doc) == {'cells', 'matches', 'total'}
    assert (doc['matches'], doc['total']) == (8, 9)
    assert set(doc['cells'][0]) == set(tables.CELL_FIELDS)
    json.dumps(doc)


def test_markdown_layout_is_the_papers():
    text = tables.to_markdown(_cells('table5', {3: 'S'}), 'stiffness_ratio')
    lines = text.splitlines()
    assert lines[0] == '| amplitude | n=1 | n=2 | n=4 | n=8 | n=16 |'
    assert [ln.split('|')[1].strip() for ln in lines[2:6]] == ['0.05 mm', '0.1 mm', '0.3 mm',
                                                               '0.5 mm']
    assert '**S / 0 (1.00)**' in lines[2]
    assert 'Matches: 19/20.' in text


def test_csv_has_a_row_per_cell():
    rows = tables.to_csv(_cells('table3')).strip().splitlines()
    assert rows[0].split(',') == list(tables.CELL_FIELDS)
    assert len(rows) == 1 + 9
