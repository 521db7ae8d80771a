<?xml version="1.0" encoding="UTF-8"?>
<!-- The MPEG-4 Face and Body Animation file types (ISO/IEC 14496-2), for shared-mime-info:
     installed as /usr/share/mime/packages/fbaview.xml by the Debian package (issue #17).
     None of these types is registered with IANA, hence the x- names. -->
<mime-info xmlns="http://www.freedesktop.org/standards/shared-mime-info">
  <mime-type type="application/x-mpeg4-fba">
    <comment>MPEG-4 face and body animation stream</comment>
    <acronym>FBA</acronym>
    <expanded-acronym>Face and Body Animation</expanded-acronym>
    <generic-icon name="video-x-generic"/>
    <!-- fba_object_start_code 0x000001BA (docs/BITSTREAM.md §1, §2.1). MPEG-1/2 program streams
         start with the same code (their pack header), so the byte after it must also be an
         FBA plane: the first plane is intra, so its first bit (is_intra) is 1, while a pack
         header's next byte starts 01 (MPEG-2) or 0010 (MPEG-1); or the 0x7F stuffing byte and
         an optional fba_object_plane_start_code 0x000001BB. -->
    <magic priority="60">
      <match type="big32" value="0x000001ba" offset="0">
        <match type="byte" value="0x80" mask="0x80" offset="4"/>
        <match type="string" value="\x7f\x00\x00\x01\xbb" offset="4"/>
      </match>
    </magic>
    <glob pattern="*.fba"/>
  </mime-type>
  <mime-type type="text/x-mpeg4-fap">
    <comment>MPEG-4 face animation parameters</comment>
    <acronym>FAP</acronym>
    <expanded-acronym>Facial Animation Parameters</expanded-acronym>
    <sub-class-of type="text/plain"/>
    <generic-icon name="text-x-generic"/>
    <glob pattern="*.fap"/>
  </mime-type>
  <mime-type type="text/x-mpeg4-bap">
    <comment>MPEG-4 body animation parameters</comment>
    <acronym>BAP</acronym>
    <expanded-acronym>Body Animation Parameters</expanded-acronym>
    <sub-class-of type="text/plain"/>
    <generic-icon name="text-x-generic"/>
    <glob pattern="*.bap"/>
  </mime-type>
  <mime-type type="text/x-mpeg4-epf">
    <comment>MPEG-4 FBA encoder parameters</comment>
    <acronym>EPF</acronym>
    <expanded-acronym>Encoder Parameter File</expanded-acronym>
    <sub-class-of type="text/plain"/>
    <generic-icon name="text-x-generic"/>
    <glob pattern="*.epf"/>
  </mime-type>
</mime-info>
