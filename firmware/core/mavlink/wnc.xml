<?xml version="1.0"?>
<!--
  WNC project dialect: frames of the synchronised transmission scheme of thesis section 3.2.8.
  Message ids 44800..44801 lie in a range used by no dialect shipped with pymavlink 2.4.50
  (checked against every XML in pymavlink/dialects/v20: ids used there are 0..513, 8002..17158,
  42000..42001, 50001..52001, 60000..60047), away from 0..255 and from common.xml's ranges.
  The C core (firmware/core/wnc_codec.c) and the Python ground station both use this file; the
  C headers are generated from it by pymavlink's mavgen at build time (mk/core.mk).
  Field order matters: MAVLink 2 sorts fields by size (stable), and trims trailing zero bytes of the
  payload; n_slots (never zero) is the last uint8 so that normal frames are never truncated.
  WNC_GROUP carries a slot group (several signals in one frame): its values are an extension
  field, because MAVLink 2 does not reorder extensions, so the array stays at the end of the
  payload and trailing-zero truncation keeps a short group's frame short (a group of k values is
  9 + 4k bytes, less when its last values are 0). The array length, 20, is the largest group whose
  signed frame fits one IEEE 802.15.4 PSDU of 127 B with 11 B of MAC overhead (MHR 9 + FCS 2):
  10 + 89 + 2 + 13 = 114 B of MAVLink, 125 B of PSDU (unsigned: 101 B and 112 B).
-->
<mavlink>
  <version>1</version>
  <dialect>0</dialect>
  <messages>
    <message id="44800" name="WNC_SLOT">
      <description>One copy of value slot `slot` of a synchronisation cycle (thesis 3.2.8, step 3).</description>
      <field type="uint32_t" name="cycle">Cycle counter of the transmitter (increments by one per cycle of (n_s+1) slots).</field>
      <field type="float" name="value">Value phi_slot(t0) sampled and held at the start of the cycle.</field>
      <field type="uint8_t" name="link_id">Link identifier (one transmitter/receiver pair).</field>
      <field type="uint8_t" name="slot">Slot index i-1, 0..n_slots-1.</field>
      <field type="uint8_t" name="repeat">Repeat index within the slot, 0..r_p-1 (sub-period T_s/r_p).</field>
      <field type="uint8_t" name="n_slots">Number of value slots n_s of the cycle (1..WNC_MAX_SIGNALS).</field>
    </message>
    <message id="44801" name="WNC_DONE">
      <description>One copy of the loop-completion frame, slot n_s+1 of the cycle (thesis 3.2.8, step 6).</description>
      <field type="uint32_t" name="cycle">Cycle counter of the transmitter.</field>
      <field type="uint8_t" name="link_id">Link identifier.</field>
      <field type="uint8_t" name="repeat">Repeat index within the completion slot, 0..r_p-1.</field>
      <field type="uint8_t" name="n_slots">Number of value slots n_s of the cycle.</field>
    </message>
    <message id="44802" name="WNC_GROUP">
      <description>One copy of slot group `slot` of a synchronisation cycle: the n_values signals of the group, sampled and held at the start of the cycle (thesis 3.2.8, step 3, with a group of signals per slot).</description>
      <field type="uint32_t" name="cycle">Cycle counter of the transmitter (increments by one per cycle of (n_g+1) slots).</field>
      <field type="uint8_t" name="link_id">Link identifier (one transmitter/receiver pair).</field>
      <field type="uint8_t" name="slot">Group (slot) index, 0..n_slots-1.</field>
      <field type="uint8_t" name="repeat">Repeat index within the slot, 0..r_p-1 (sub-period T_s/r_p).</field>
      <field type="uint8_t" name="n_slots">Number of value slots (groups) n_g of the cycle.</field>
      <field type="uint8_t" name="n_values">Number of signals in this group, 1..20.</field>
      <extensions/>
      <field type="float[20]" name="values">Values of the group's signals, in the group's order; entries from n_values on are 0.</field>
    </message>
  </messages>
</mavlink>
