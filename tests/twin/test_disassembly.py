"""The secure-removal-order search: it finds an order where one exists, and reports none for a pile
whose objects are held in place by the load on them (seen in the oracle's insecure picks)."""

from twin.disassembly import secure_removal_order


def test_a_plain_pile_has_a_secure_order_over_all_its_objects():
    d = secure_removal_order(3_000_000)
    assert d.exists
    assert sorted(d.order) == [1, 2, 3, 4]


def test_a_cup_pressed_on_its_side_by_a_book_has_none():
    # Pile 3,000,019: a book leans across a cup, tilting it 41°; lifting the book lets the cup fall
    # back. The ball beside them can go securely, but then the book must (the cup is under it).
    assert not secure_removal_order(3_000_019).exists
